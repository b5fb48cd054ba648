//! Drawing a world as SVG: arena, rooms, walls, floor paint (gateways, target), cylinders in
//! their blob colours, and optionally each robot's path from a trace.
//!
//! Hand-written SVG rather than plotters: the drawing is geometry in metres, one `<g>` with a
//! y-flip, so every shape maps one to one to the simulator's.

use std::fmt::Write;

use crate::sim::World;
use crate::sim::spec::PaintShape;

/// Pixels per metre.
const SCALE: f32 = 60.0;
const MARGIN: f32 = 30.0;

fn rgb(c: [u8; 3]) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// A robot's path: (x, y) points in metres, in order.
pub type Path = Vec<(f32, f32)>;

/// Draws `world` with `paths` (one per robot, may be empty).
pub fn world_svg(world: &World, paths: &[Path]) -> String {
    let (w, h) = (world.size.x, world.size.y);
    let (pw, ph) = (w * SCALE + 2.0 * MARGIN, h * SCALE + 2.0 * MARGIN + 24.0);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{pw:.0}" height="{ph:.0}" viewBox="0 0 {pw:.0} {ph:.0}" font-family="sans-serif">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{MARGIN}" y="20" font-size="16">{} — {} room{}, {} cylinder{}, {} robot{}</text>"#,
        escape(&world.name),
        world.rooms.len(),
        if world.rooms.len() == 1 { "" } else { "s" },
        world.cylinders.len(),
        if world.cylinders.len() == 1 { "" } else { "s" },
        world.starts.len(),
        if world.starts.len() == 1 { "" } else { "s" },
    );
    // World coordinates: metres, y up.
    let _ = writeln!(
        s,
        r#"<g transform="translate({MARGIN},{:.1}) scale({SCALE},-{SCALE})">"#,
        24.0 + MARGIN + h * SCALE
    );
    let _ = writeln!(
        s,
        r##"<rect x="0" y="0" width="{w}" height="{h}" fill="#ffffff" stroke="#999" stroke-width="0.01"/>"##
    );
    for p in &world.paint {
        let fill = rgb(p.rgb);
        match p.shape {
            PaintShape::Rect(r) => {
                let z = r.size();
                let _ = writeln!(
                    s,
                    r#"<rect x="{}" y="{}" width="{}" height="{}" fill="{fill}"/>"#,
                    r.min.x, r.min.y, z.x, z.y
                );
            }
            PaintShape::Disk { center, radius } => {
                let _ = writeln!(
                    s,
                    r#"<circle cx="{}" cy="{}" r="{radius}" fill="{fill}"/>"#,
                    center.x, center.y
                );
            }
        }
    }
    for b in &world.walls {
        let (min, max) = (b.mins, b.maxs);
        // Boundary boxes lie outside the arena; clip them to a visible frame.
        let (x0, y0) = (min.x.max(-0.05), min.y.max(-0.05));
        let (x1, y1) = (max.x.min(w + 0.05), max.y.min(h + 0.05));
        if x1 > x0 && y1 > y0 {
            let _ = writeln!(
                s,
                r##"<rect x="{x0}" y="{y0}" width="{}" height="{}" fill="#444"/>"##,
                x1 - x0,
                y1 - y0
            );
        }
    }
    for c in &world.cylinders {
        let colour = world
            .blobs
            .get(c.blob.0 as usize)
            .map_or([128, 128, 128], |b| b.rgb);
        let _ = writeln!(
            s,
            r##"<circle cx="{}" cy="{}" r="{}" fill="{}" stroke="#222" stroke-width="0.01"/>"##,
            c.center.x,
            c.center.y,
            c.radius,
            rgb(colour)
        );
    }
    for (i, path) in paths.iter().enumerate() {
        if path.len() < 2 {
            continue;
        }
        let hue = (i * 137) % 360;
        let mut d = String::new();
        for (k, (x, y)) in path.iter().enumerate() {
            let _ = write!(d, "{}{x:.3},{y:.3} ", if k == 0 { "M" } else { "L" });
        }
        let _ = writeln!(
            s,
            r#"<path d="{d}" fill="none" stroke="hsl({hue},70%,45%)" stroke-width="0.02" stroke-opacity="0.8"/>"#
        );
    }
    for (i, p) in world.starts.iter().enumerate() {
        let end = paths.get(i).and_then(|p| p.last()).copied();
        let (x, y) = end.unwrap_or((p.pos.x, p.pos.y));
        let _ = writeln!(
            s,
            r##"<circle cx="{x}" cy="{y}" r="0.035" fill="#1f77b4" stroke="black" stroke-width="0.005"/>"##
        );
    }
    let _ = writeln!(s, "</g>");
    // Room labels, in screen coordinates so the text is upright.
    for r in &world.rooms {
        let c = (r.rect.min + r.rect.max) * 0.5;
        let (x, y) = (
            MARGIN + c.x * SCALE,
            24.0 + MARGIN + (h - r.rect.max.y) * SCALE + 18.0,
        );
        let _ = writeln!(
            s,
            r##"<text x="{x:.1}" y="{y:.1}" font-size="14" text-anchor="middle" fill="#555">{}</text>"##,
            escape(&r.name)
        );
    }
    let _ = writeln!(s, "</svg>");
    s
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
        let world = World::build(&spec, 2, &mut rng).unwrap();
        let svg = world_svg(&world, &[vec![(1.0, 6.0), (2.0, 7.0)]]);
        assert!(svg.starts_with("<svg"));
        assert!(svg.contains(">R3</text>"));
        assert_eq!(svg.matches("<path").count(), 1);
        assert!(svg.matches("<circle").count() >= world.cylinders.len() + 2);
    }
}
