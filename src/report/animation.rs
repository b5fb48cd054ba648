//! Animated GIFs of a recorded trial, drawn headless (no display, no browser) with the
//! viewer page's drawing: the arena, floor paint (gateways as openings), walls, cylinders,
//! the target, 30 s trails, robots coloured by behaviour with heading, found ring,
//! knowledge mark and number, and a progress bar for the time. Room names and the legend,
//! which need a font, are left out. No IO: the caller writes the bytes.
//!
//! Drawing is tiny-skia (anti-aliased); each frame is mapped to one fixed palette built from
//! the trial's colours (and blends of them with white, black and grey), each distinct pixel
//! colour looked up once, so encoding needs no per-frame quantiser.

use std::collections::HashMap;

use tiny_skia::{Color, FillRule, Paint, PathBuilder, Pixmap, Rect, Stroke, StrokeDash, Transform};

use crate::experiment::trace::{NONE, TraceMeta};
use crate::report::viewer::Frames;

/// The viewer's behaviour colours, in order (`assets/viewer.html`: PALETTE).
const PALETTE: [[u8; 3]; 15] = [
    [0x1f, 0x77, 0xb4],
    [0xff, 0x7f, 0x0e],
    [0x2c, 0xa0, 0x2c],
    [0xd6, 0x27, 0x28],
    [0x94, 0x67, 0xbd],
    [0x8c, 0x56, 0x4b],
    [0xe3, 0x77, 0xc2],
    [0x17, 0xbe, 0xcf],
    [0xbc, 0xbd, 0x22],
    [0x7f, 0x7f, 0x7f],
    [0x39, 0x3b, 0x79],
    [0x63, 0x79, 0x39],
    [0x8c, 0x6d, 0x31],
    [0x84, 0x3c, 0x39],
    [0x7b, 0x41, 0x73],
];
const NO_BEHAVIOUR: [u8; 3] = [0xbb, 0xbb, 0xbb];
const FOUND: [u8; 3] = [0xe6, 0xb8, 0x00];
const TARGET: [u8; 3] = [0xd6, 0x27, 0x28];
/// Robots are drawn at least this many pixels in radius, as on the page.
const ROBOT_PX: f32 = 7.0;
/// Trail steps (older is paler) and length, s.
const TRAIL_STEPS: usize = 6;
const TRAIL_SECONDS: f64 = 30.0;

/// What to render.
#[derive(Clone, Debug)]
pub struct GifOptions {
    /// Image width, px (the height follows the arena).
    pub width: u32,
    /// Trial time span, s (None: from the start / to the end).
    pub start: Option<f64>,
    pub end: Option<f64>,
    /// Trial seconds per second of animation.
    pub speed: f64,
    /// Animation frames per second.
    pub fps: u32,
    /// Draw each robot's number beside it.
    pub numbers: bool,
    /// Draw trails.
    pub trails: bool,
}

impl Default for GifOptions {
    fn default() -> GifOptions {
        GifOptions {
            width: 640,
            start: None,
            end: None,
            speed: 10.0,
            fps: 10,
            numbers: true,
            trails: true,
        }
    }
}

fn behaviour_colour(b: u16) -> [u8; 3] {
    if b == NONE {
        NO_BEHAVIOUR
    } else {
        PALETTE[b as usize % PALETTE.len()]
    }
}

fn mix(a: [u8; 3], b: [u8; 3], t: f32) -> [u8; 3] {
    let m = |x: u8, y: u8| (x as f32 + (y as f32 - x as f32) * t).round() as u8;
    [m(a[0], b[0]), m(a[1], b[1]), m(a[2], b[2])]
}

fn paint_of(c: [u8; 3]) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color(Color::from_rgba8(c[0], c[1], c[2], 255));
    p.anti_alias = true;
    p
}

/// A 3x5 pixel font of the digits, one row of three bits per line, top first.
const DIGITS: [[u8; 5]; 10] = [
    [7, 5, 5, 5, 7],
    [2, 6, 2, 2, 7],
    [7, 1, 7, 4, 7],
    [7, 1, 7, 1, 7],
    [5, 5, 7, 1, 1],
    [7, 4, 7, 1, 7],
    [7, 4, 7, 5, 7],
    [7, 1, 1, 1, 1],
    [7, 5, 7, 5, 7],
    [7, 5, 7, 1, 7],
];

struct Canvas {
    pix: Pixmap,
    s: f32,
    margin: f32,
    height_m: f32,
}

impl Canvas {
    fn x(&self, x: f32) -> f32 {
        self.margin + x * self.s
    }
    fn y(&self, y: f32) -> f32 {
        self.margin + (self.height_m - y) * self.s
    }
    fn rect(&mut self, r: [f32; 4], c: [u8; 3]) {
        // Clipped to the image: tiny-skia expects rectangles inside it.
        let (w, h) = (self.pix.width() as f32, self.pix.height() as f32);
        let (x0, y0) = (self.x(r[0]).clamp(0.0, w), self.y(r[3]).clamp(0.0, h));
        let (x1, y1) = (self.x(r[2]).clamp(0.0, w), self.y(r[1]).clamp(0.0, h));
        // NOTE: as a path, not `fill_rect`, whose anti-aliased scan of a rectangle under two
        // pixels wide trips a debug assertion of tiny-skia 0.11.
        if let Some(rect) = Rect::from_ltrb(x0, y0, x1, y1) {
            self.pix.fill_path(
                &PathBuilder::from_rect(rect),
                &paint_of(c),
                FillRule::Winding,
                Transform::identity(),
                None,
            );
        }
    }
    fn disk_px(
        &mut self,
        cx: f32,
        cy: f32,
        r: f32,
        fill: Option<[u8; 3]>,
        stroke: Option<([u8; 3], f32)>,
    ) {
        let Some(path) = PathBuilder::from_circle(cx, cy, r.max(0.5)) else {
            return;
        };
        if let Some(c) = fill {
            self.pix.fill_path(
                &path,
                &paint_of(c),
                FillRule::Winding,
                Transform::identity(),
                None,
            );
        }
        if let Some((c, w)) = stroke {
            let stroke = Stroke {
                width: w,
                ..Stroke::default()
            };
            self.pix
                .stroke_path(&path, &paint_of(c), &stroke, Transform::identity(), None);
        }
    }
    fn line(&mut self, pts: &[(f32, f32)], c: [u8; 3], w: f32, dash: Option<[f32; 2]>) {
        let mut pb = PathBuilder::new();
        let Some(&(x0, y0)) = pts.first() else {
            return;
        };
        pb.move_to(x0, y0);
        for &(x, y) in &pts[1..] {
            pb.line_to(x, y);
        }
        let Some(path) = pb.finish() else {
            return;
        };
        let stroke = Stroke {
            width: w,
            line_cap: tiny_skia::LineCap::Round,
            line_join: tiny_skia::LineJoin::Round,
            dash: dash.and_then(|d| StrokeDash::new(d.to_vec(), 0.0)),
            ..Stroke::default()
        };
        self.pix
            .stroke_path(&path, &paint_of(c), &stroke, Transform::identity(), None);
    }
    /// Digits of `n` at (x, y) (top left, rounded to whole pixels), `k` whole px per font
    /// pixel, black on a white halo.
    fn number(&mut self, n: usize, x: f32, y: f32, k: f32) {
        let (x, y, k) = (x.round(), y.round(), k.round().max(1.0));
        let text = n.to_string();
        for (halo, colour) in [(true, [255, 255, 255]), (false, [0, 0, 0])] {
            for (i, ch) in text.bytes().enumerate() {
                let glyph = DIGITS[(ch - b'0') as usize];
                for (row, bits) in glyph.iter().enumerate() {
                    for col in 0..3 {
                        if bits >> (2 - col) & 1 == 1 {
                            let px = x + (i as f32 * 4.0 + col as f32) * k;
                            let py = y + row as f32 * k;
                            let grow = if halo { (k / 2.0).ceil() } else { 0.0 };
                            if let Some(r) = Rect::from_xywh(
                                px - grow,
                                py - grow,
                                k + 2.0 * grow,
                                k + 2.0 * grow,
                            ) {
                                let mut p = paint_of(colour);
                                p.anti_alias = false;
                                self.pix.fill_rect(r, &p, Transform::identity(), None);
                            }
                        }
                    }
                }
            }
        }
    }
}

/// Every colour a frame is drawn with, and blends of them (the anti-aliased edges).
fn palette(meta: &TraceMeta) -> Vec<[u8; 3]> {
    let scene = &meta.scene;
    let mut base: Vec<[u8; 3]> = PALETTE.to_vec();
    base.extend([NO_BEHAVIOUR, FOUND, TARGET]);
    base.extend(scene.blobs.iter().map(|b| b.rgb));
    base.extend(scene.paint.iter().map(|p| p.rgb));
    let mut list: Vec<[u8; 3]> = Vec::new();
    let add = |c: [u8; 3], list: &mut Vec<[u8; 3]>| {
        if !list.contains(&c) {
            list.push(c);
        }
    };
    for g in 0..=16u32 {
        let v = (g * 255 / 16) as u8;
        add([v, v, v], &mut list);
    }
    for c in [
        [0xf4, 0xf4, 0xf4],
        [0x44, 0x44, 0x44],
        [0x22, 0x22, 0x22],
        [0x55, 0x55, 0x55],
    ] {
        add(c, &mut list);
    }
    for &c in &base {
        add(c, &mut list);
        for t in [0.5, 0.82] {
            add(mix(c, [255, 255, 255], t), &mut list);
        }
        add(mix(c, [0, 0, 0], 0.5), &mut list);
    }
    for c in PALETTE.iter().chain([&NO_BEHAVIOUR]) {
        for q in 0..TRAIL_STEPS {
            add(trail_colour(*c, q), &mut list);
        }
    }
    list.truncate(256);
    list
}

fn trail_colour(c: [u8; 3], step: usize) -> [u8; 3] {
    // The page's alpha over white: 0.08 + 0.6 (q + 1) / steps.
    let alpha = 0.08 + 0.6 * (step as f32 + 1.0) / TRAIL_STEPS as f32;
    mix([255, 255, 255], c, alpha)
}

/// The frames an animation of `frames` shows under `opts`: indices into the kept frames.
pub fn schedule(meta: &TraceMeta, ticks: &[u64], opts: &GifOptions) -> Vec<usize> {
    let tps = meta.ticks_per_second.max(1) as f64;
    let (Some(&first), Some(&last)) = (ticks.first(), ticks.last()) else {
        return Vec::new();
    };
    let start = opts
        .start
        .map_or(first as f64, |s| (s * tps).max(first as f64));
    let end = opts.end.map_or(last as f64, |e| (e * tps).min(last as f64));
    let step = (opts.speed * tps / opts.fps.max(1) as f64).max(1e-9);
    let mut out = Vec::new();
    let mut t = start;
    while t <= end + 1e-9 {
        let f = ticks
            .partition_point(|&k| (k as f64) <= t)
            .saturating_sub(1);
        out.push(f);
        t += step;
    }
    out
}

/// The animated GIF of `frames` (a loop).
pub fn gif(meta: &TraceMeta, frames: &Frames, opts: &GifOptions) -> Result<Vec<u8>, String> {
    let scene = &meta.scene;
    let ticks = frames.ticks();
    let shown = schedule(meta, ticks, opts);
    if shown.is_empty() {
        return Err("the time span holds no recorded frame".into());
    }
    if shown.len() > 20_000 {
        return Err(format!(
            "{} frames is too long an animation: raise --speed or narrow --start/--end",
            shown.len()
        ));
    }
    let margin = 12.0f32;
    let width = opts.width.clamp(64, 4096);
    let s = (width as f32 - 2.0 * margin) / scene.width.max(1e-3);
    let height = ((scene.height * s + 2.0 * margin).round() as u32 + 6).clamp(16, 8192);
    let pal = palette(meta);
    let flat: Vec<u8> = pal.iter().flatten().copied().collect();
    let mut out = Vec::new();
    {
        let mut enc = gif::Encoder::new(&mut out, width as u16, height as u16, &flat)
            .map_err(|e| e.to_string())?;
        enc.set_repeat(gif::Repeat::Infinite)
            .map_err(|e| e.to_string())?;
        let mut cache: HashMap<[u8; 3], u8> = HashMap::new();
        let mut indices = vec![0u8; (width * height) as usize];
        let delay = (100.0 / opts.fps.max(1) as f64).round().max(2.0) as u16;
        for (i, &f) in shown.iter().enumerate() {
            let mut c = Canvas {
                pix: Pixmap::new(width, height).ok_or("cannot allocate the image")?,
                s,
                margin,
                height_m: scene.height,
            };
            draw(&mut c, meta, frames, f, opts);
            // Progress along the bottom.
            let done = (i + 1) as f32 / shown.len() as f32;
            let bar = (width as f32 * done).round().max(1.0);
            if let Some(r) = Rect::from_xywh(0.0, height as f32 - 4.0, bar, 4.0) {
                let mut p = paint_of([0x44, 0x44, 0x44]);
                p.anti_alias = false;
                c.pix.fill_rect(r, &p, Transform::identity(), None);
            }
            for (k, px) in c.pix.pixels().iter().enumerate() {
                let rgb = px.demultiply();
                let key = [rgb.red(), rgb.green(), rgb.blue()];
                indices[k] = *cache.entry(key).or_insert_with(|| nearest(&pal, key));
            }
            let mut frame =
                gif::Frame::from_indexed_pixels(width as u16, height as u16, indices.clone(), None);
            frame.delay = delay;
            enc.write_frame(&frame).map_err(|e| e.to_string())?;
        }
    }
    Ok(out)
}

fn nearest(pal: &[[u8; 3]], c: [u8; 3]) -> u8 {
    let d = |p: &[u8; 3]| {
        (0..3)
            .map(|i| (p[i] as i32 - c[i] as i32).pow(2))
            .sum::<i32>()
    };
    pal.iter()
        .enumerate()
        .min_by_key(|(_, p)| d(p))
        .map_or(0, |(i, _)| i as u8)
}

/// One frame, as the page's `draw()`.
fn draw(c: &mut Canvas, meta: &TraceMeta, frames: &Frames, f: usize, opts: &GifOptions) {
    let scene = &meta.scene;
    c.pix.fill(Color::from_rgba8(0xf4, 0xf4, 0xf4, 255));
    c.rect([0.0, 0.0, scene.width, scene.height], [255, 255, 255]);
    for p in &scene.paint {
        match (p.kind.as_str(), p.rect, p.disk) {
            ("target", _, _) => {}
            ("gateway", Some(r), _) => {
                // An opening: a light tint with a dashed outline.
                c.rect(r, mix(p.rgb, [255, 255, 255], 0.82));
                let (x0, y0, x1, y1) = (c.x(r[0]), c.y(r[3]), c.x(r[2]), c.y(r[1]));
                c.line(
                    &[(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)],
                    [0x55, 0x55, 0x55],
                    1.5,
                    Some([4.0, 3.0]),
                );
            }
            (_, Some(r), _) => c.rect(r, p.rgb),
            (_, None, Some(d)) => {
                let (x, y) = (c.x(d[0]), c.y(d[1]));
                c.disk_px(x, y, d[2] * c.s, Some(p.rgb), None);
            }
            _ => {}
        }
    }
    for w in &scene.walls {
        c.rect(*w, [0x44, 0x44, 0x44]);
    }
    for cyl in &scene.cylinders {
        let rgb = scene
            .blobs
            .get(cyl.blob as usize)
            .map_or([0x88, 0x88, 0x88], |b| b.rgb);
        let (x, y) = (c.x(cyl.x), c.y(cyl.y));
        c.disk_px(
            x,
            y,
            cyl.r * c.s,
            Some(rgb),
            Some(([0x22, 0x22, 0x22], 1.0)),
        );
    }
    let n = frames.robots();
    let rows = frames.rows();
    let row = |k: usize, r: usize| &rows[k * n + r];
    let rpx = (scene.robot_radius * c.s).max(ROBOT_PX);
    if opts.trails {
        let stride = frames.stride().max(1) as f64;
        let back = (TRAIL_SECONDS * meta.ticks_per_second as f64 / stride).ceil() as usize;
        let from = f.saturating_sub(back);
        let span = f - from + 1;
        for r in 0..n {
            for q in 0..TRAIL_STEPS {
                let k0 = from + 1 + q * (span - 1) / TRAIL_STEPS;
                let k1 = from + (q + 1) * (span - 1) / TRAIL_STEPS;
                let mut k = k0;
                while k <= k1 {
                    let b = row(k, r).behaviour;
                    let mut pts = vec![(c.x(row(k - 1, r).x), c.y(row(k - 1, r).y))];
                    while k <= k1 && row(k, r).behaviour == b {
                        pts.push((c.x(row(k, r).x), c.y(row(k, r).y)));
                        k += 1;
                    }
                    c.line(&pts, trail_colour(behaviour_colour(b), q), 2.0, None);
                }
            }
        }
    }
    for r in 0..n {
        let p = row(f, r);
        let (x, y) = (c.x(p.x), c.y(p.y));
        if p.found {
            c.disk_px(x, y, rpx + 4.0, None, Some((FOUND, 3.0)));
        }
        c.disk_px(
            x,
            y,
            rpx,
            Some(behaviour_colour(p.behaviour)),
            Some(([0, 0, 0], 1.0)),
        );
        let h = p.heading;
        c.line(
            &[
                (x, y),
                (x + h.cos() * (rpx + 5.0), y - h.sin() * (rpx + 5.0)),
            ],
            [0, 0, 0],
            2.0,
            None,
        );
        if p.knows {
            c.disk_px(
                x,
                y,
                (rpx * 0.38).max(2.5),
                Some([255, 255, 255]),
                Some(([0, 0, 0], 1.0)),
            );
        }
        if opts.numbers {
            c.number(r, x + rpx + 2.0, y - rpx - 8.0, 2.0);
        }
    }
    if let Some(t) = scene.target {
        let rgb = scene
            .paint
            .iter()
            .find(|p| p.kind == "target")
            .map_or(TARGET, |p| p.rgb);
        let (x, y) = (c.x(t[0]), c.y(t[1]));
        c.disk_px(x, y, t[2] * c.s, Some(rgb), None);
        c.disk_px(x, y, (t[2] * c.s).max(6.0), None, Some(([0, 0, 0], 2.5)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trail_colours_and_digits_are_in_the_palette_range() {
        assert_eq!(
            trail_colour([0, 0, 0], TRAIL_STEPS - 1),
            mix([255; 3], [0; 3], 0.68)
        );
        assert_eq!(nearest(&[[0, 0, 0], [250, 250, 250]], [240, 240, 240]), 1);
        assert!(DIGITS.iter().flatten().all(|&b| b < 8));
    }
}
