//! Drawing a world as SVG: arena, rooms, walls, floor paint (gateways), cylinders in their
//! blob colours, optionally each robot's path from a trace, the target on top, a legend.
//!
//! Hand-written SVG rather than plotters: the drawing is geometry in metres, one `<g>` with a
//! y-flip, so every shape maps one to one to the simulator's.

use std::fmt::Write;

use crate::experiment::trace::Scene;

/// Pixels per metre.
const SCALE: f32 = 60.0;
const MARGIN: f32 = 30.0;
/// Height of the title line, px.
const TITLE: f32 = 24.0;
/// Width of the legend column right of the arena, px.
const LEGEND: f32 = 190.0;

fn rgb(c: [u8; 3]) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// A robot's path: (x, y) points in metres, in order.
pub type Path = Vec<(f32, f32)>;

/// Robot `i`'s colour: hues spread by the golden angle, so neighbours in index differ.
fn robot_colour(i: usize) -> String {
    format!("hsl({},70%,42%)", (i * 137) % 360)
}

/// Draws `scene` with `paths` (one per robot, may be empty): walls, floor paint, cylinders
/// in their object colours, each robot's path in its own colour with a start marker (ring) and
/// an end marker (disk), the target on top of everything, and a legend.
pub fn world_svg(scene: &Scene, paths: &[Path]) -> String {
    let (w, h) = (scene.width, scene.height);
    let (pw, ph) = (
        w * SCALE + 2.0 * MARGIN + LEGEND,
        h * SCALE + 2.0 * MARGIN + TITLE,
    );
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{pw:.0}" height="{ph:.0}" viewBox="0 0 {pw:.0} {ph:.0}" font-family="sans-serif">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let robots = if paths.is_empty() {
        scene.starts.len()
    } else {
        paths.len()
    };
    let _ = writeln!(
        s,
        r#"<text x="{MARGIN}" y="20" font-size="16">{} — {} room{}, {} cylinder{}, {} robot{}</text>"#,
        escape(&scene.name),
        scene.rooms.len(),
        plural(scene.rooms.len()),
        scene.cylinders.len(),
        plural(scene.cylinders.len()),
        robots,
        plural(robots),
    );
    // World coordinates: metres, y up.
    let _ = writeln!(
        s,
        r#"<g transform="translate({MARGIN},{:.1}) scale({SCALE},-{SCALE})">"#,
        TITLE + MARGIN + h * SCALE
    );
    let _ = writeln!(
        s,
        r##"<rect x="0" y="0" width="{w}" height="{h}" fill="#ffffff" stroke="#999" stroke-width="0.01"/>"##
    );
    let disk = |s: &mut String, d: [f32; 3], fill: &str, extra: &str| {
        let _ = writeln!(
            s,
            r#"<circle cx="{}" cy="{}" r="{}" fill="{fill}"{extra}/>"#,
            d[0], d[1], d[2]
        );
    };
    for p in scene.paint.iter().filter(|p| p.kind != "target") {
        let fill = rgb(p.rgb);
        if let Some(r) = p.rect {
            let _ = writeln!(
                s,
                r#"<rect x="{}" y="{}" width="{}" height="{}" fill="{fill}"/>"#,
                r[0],
                r[1],
                r[2] - r[0],
                r[3] - r[1]
            );
        } else if let Some(d) = p.disk {
            disk(&mut s, d, &fill, "");
        }
    }
    for b in &scene.walls {
        let _ = writeln!(
            s,
            r##"<rect x="{}" y="{}" width="{}" height="{}" fill="#444"/>"##,
            b[0],
            b[1],
            b[2] - b[0],
            b[3] - b[1]
        );
    }
    for c in &scene.cylinders {
        let colour = scene
            .blobs
            .get(c.blob as usize)
            .map_or([128, 128, 128], |b| b.rgb);
        disk(
            &mut s,
            [c.x, c.y, c.r],
            &rgb(colour),
            r##" stroke="#222" stroke-width="0.01""##,
        );
    }
    // Markers are drawn larger than an e-puck (3.5 cm is 2 px here), so they can be seen.
    let radius = scene.robot_radius.max(0.07);
    for (i, path) in paths.iter().enumerate() {
        if path.len() >= 2 {
            let mut d = String::new();
            for (k, (x, y)) in path.iter().enumerate() {
                let _ = write!(d, "{}{x:.3},{y:.3} ", if k == 0 { "M" } else { "L" });
            }
            let _ = writeln!(
                s,
                r#"<path d="{d}" fill="none" stroke="{}" stroke-width="0.02" stroke-opacity="0.75"/>"#,
                robot_colour(i)
            );
        }
        if let (Some(&(x0, y0)), Some(&(x1, y1))) = (path.first(), path.last()) {
            let c = robot_colour(i);
            let ring = format!(r#" stroke="{c}" stroke-width="0.012""#);
            disk(&mut s, [x0, y0, radius], "none", &ring);
            disk(
                &mut s,
                [x1, y1, radius],
                &c,
                r##" stroke="black" stroke-width="0.005""##,
            );
        }
    }
    if paths.is_empty() {
        for p in &scene.starts {
            disk(
                &mut s,
                [p[0], p[1], radius],
                "#1f77b4",
                r##" stroke="black" stroke-width="0.005""##,
            );
        }
    }
    // The target last, so no path or robot hides it.
    if let Some(t) = scene.target {
        let colour = scene
            .paint
            .iter()
            .find(|p| p.kind == "target")
            .map_or([214, 39, 40], |p| p.rgb);
        disk(
            &mut s,
            t,
            &rgb(colour),
            r##" fill-opacity="0.85" stroke="black" stroke-width="0.02""##,
        );
    }
    let _ = writeln!(s, "</g>");
    // Room labels, in screen coordinates so the text is upright.
    for r in &scene.rooms {
        let (x, y) = (
            MARGIN + (r.rect[0] + r.rect[2]) * 0.5 * SCALE,
            TITLE + MARGIN + (h - r.rect[3]) * SCALE + 18.0,
        );
        let _ = writeln!(
            s,
            r##"<text x="{x:.1}" y="{y:.1}" font-size="14" text-anchor="middle" fill="#555">{}</text>"##,
            escape(&r.name)
        );
    }
    legend(
        &mut s,
        scene,
        paths.len(),
        MARGIN * 1.5 + w * SCALE,
        TITLE + MARGIN,
    );
    let _ = writeln!(s, "</svg>");
    s
}

fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

/// The legend: the target, each object class on the floor, then robots (colour, markers).
fn legend(s: &mut String, scene: &Scene, robots: usize, x: f32, y: f32) {
    // (fill, stroke, label); an empty fill and stroke draw no swatch.
    let mut entries: Vec<(String, &str, String)> = Vec::new();
    if scene.target.is_some() {
        let colour = scene
            .paint
            .iter()
            .find(|p| p.kind == "target")
            .map_or([214, 39, 40], |p| p.rgb);
        entries.push((rgb(colour), "black", "target".into()));
    }
    let mut used: Vec<u16> = scene.cylinders.iter().map(|c| c.blob).collect();
    used.sort_unstable();
    used.dedup();
    for b in used {
        if let Some(blob) = scene.blobs.get(b as usize) {
            let label = if blob.landmark {
                format!("{} (landmark)", blob.name)
            } else {
                blob.name.clone()
            };
            entries.push((rgb(blob.rgb), "#222", label));
        }
    }
    if robots > 0 {
        for i in 0..robots.min(12) {
            entries.push((robot_colour(i), "black", format!("robot {i}")));
        }
        if robots > 12 {
            entries.push((String::new(), "", format!("… {} more", robots - 12)));
        }
        entries.push(("none".into(), "#555", "start".into()));
        entries.push(("#555".into(), "black", "end".into()));
    }
    for (k, (fill, stroke, label)) in entries.iter().enumerate() {
        let cy = y + 18.0 * k as f32;
        if !stroke.is_empty() {
            let _ = writeln!(
                s,
                r#"<circle cx="{:.1}" cy="{cy:.1}" r="6" fill="{fill}" stroke="{stroke}" stroke-width="1.5"/>"#,
                x + 6.0
            );
        }
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" font-size="13">{}</text>"#,
            x + 18.0,
            cy + 4.5,
            escape(label)
        );
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_rooms_cylinders_and_paths() {
        let spec = crate::sim::testing::four_rooms_spec();
        let mut rng = crate::rng::derive(1, &[]);
        let world = crate::sim::World::build(&spec, 2, &mut rng).unwrap();
        let scene = Scene::of(&world, 0.035);
        let svg = world_svg(&scene, &[vec![(1.0, 6.0), (2.0, 7.0)]]);
        assert!(svg.starts_with("<svg"));
        assert!(svg.contains(">R3</text>"));
        assert_eq!(svg.matches("<path").count(), 1);
        // Cylinders, the path's start and end markers, the target, legend dots.
        assert!(svg.matches("<circle").count() >= world.cylinders.len() + 3);
        assert!(svg.contains(">robot 0</text>") && svg.contains(">start</text>"));
        // The target is drawn after the path.
        let target = svg.rfind("fill-opacity=\"0.85\"").unwrap();
        assert!(target > svg.find("<path").unwrap());
    }
}
