//! Animated GIFs of a recorded trial, drawn headless (no display, no browser) with the
//! viewer page's drawing: the arena, floor paint (gateways as openings), walls, cylinders,
//! the target, 30 s trails, robots coloured by behaviour with heading, found ring,
//! knowledge mark and number, room names and the target's label, and under the arena the
//! time and a legend (behaviour colours, objects, marks), then a progress bar. Text is the
//! public-domain 8x8 bitmap font of `font8x8` (ASCII), drawn on a white halo as the page
//! strokes its labels. No IO: the caller writes the bytes.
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
    /// Draw the text: room names, the target's label, the time and the legend.
    pub labels: bool,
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
            labels: true,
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

/// Width and height of a glyph of the font, px (before scaling).
const GLYPH: f32 = 8.0;
const ROOM_LABEL: [u8; 3] = [0x66, 0x66, 0x66];

/// Width of `text` at `k` px per font pixel.
fn text_width(text: &str, k: f32) -> f32 {
    text.chars().count() as f32 * GLYPH * k
}

/// Px per font pixel for an image `width` px wide: 8 px letters, 16 px from 960 px.
fn text_scale(width: u32) -> f32 {
    if width >= 960 { 2.0 } else { 1.0 }
}

/// A swatch of the legend.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Swatch {
    /// A filled disk.
    Disk([u8; 3]),
    /// The target: its colour with a black ring.
    Target([u8; 3]),
    /// A gateway: a pale square with a dashed outline.
    Gateway,
    /// Found the target: a yellow ring.
    Found,
    /// Holds knowledge: a white dot with a black rim.
    Knows,
}

/// The legend under the arena, as the page's side panel lists it: behaviours (and none),
/// the objects placed, the target, gateways, and the robots' marks.
fn legend(meta: &TraceMeta) -> Vec<(Swatch, String)> {
    let scene = &meta.scene;
    let mut out: Vec<(Swatch, String)> = meta
        .behaviours
        .iter()
        .enumerate()
        .map(|(i, b)| (Swatch::Disk(behaviour_colour(i as u16)), b.clone()))
        .collect();
    out.push((Swatch::Disk(NO_BEHAVIOUR), "none".into()));
    for (i, b) in scene.blobs.iter().enumerate() {
        if scene.cylinders.iter().any(|c| c.blob as usize == i) {
            let name = if b.landmark {
                format!("{} (landmark)", b.name)
            } else {
                b.name.clone()
            };
            out.push((Swatch::Disk(b.rgb), name));
        }
    }
    if scene.target.is_some() {
        let rgb = scene
            .paint
            .iter()
            .find(|p| p.kind == "target")
            .map_or(TARGET, |p| p.rgb);
        out.push((Swatch::Target(rgb), "target".into()));
    }
    if scene.paint.iter().any(|p| p.kind == "gateway") {
        out.push((Swatch::Gateway, "gateway (opening)".into()));
    }
    out.push((Swatch::Found, "found the target".into()));
    out.push((Swatch::Knows, "holds knowledge".into()));
    out
}

/// Where each legend entry goes in rows of `width` px from `x0`: (x, row) per entry, and
/// the number of rows. An entry is a swatch, a gap and its name.
fn flow(items: &[(Swatch, String)], x0: f32, width: f32, k: f32) -> (Vec<(f32, usize)>, usize) {
    let (sw, gap) = (GLYPH * k + 4.0, 2.0 * GLYPH * k);
    let mut at = Vec::with_capacity(items.len());
    let (mut x, mut row) = (x0, 0);
    for (_, name) in items {
        let w = sw + text_width(name, k);
        if x > x0 && x + w > x0 + width {
            x = x0;
            row += 1;
        }
        at.push((x, row));
        x += w + gap;
    }
    (at, row + 1)
}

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
    /// `text` with its top left at (x, y) (rounded to whole pixels), `k` whole px per font
    /// pixel, in `colour` on a white halo (none when `halo` is false). Characters outside
    /// ASCII are drawn as `?`.
    fn text(&mut self, text: &str, x: f32, y: f32, k: f32, colour: [u8; 3], halo: bool) {
        let (x, y, k) = (x.round(), y.round(), k.round().max(1.0));
        let passes: &[(bool, [u8; 3])] = if halo {
            &[(true, [255, 255, 255]), (false, colour)]
        } else {
            &[(false, colour)]
        };
        for &(halo, colour) in passes {
            let mut p = paint_of(colour);
            p.anti_alias = false;
            let grow = if halo { k.max(1.0) } else { 0.0 };
            for (i, ch) in text.chars().enumerate() {
                let code = if ch.is_ascii() {
                    ch as usize
                } else {
                    b'?' as usize
                };
                let glyph = font8x8::legacy::BASIC_LEGACY[code];
                for (row, bits) in glyph.iter().enumerate() {
                    for col in 0..8 {
                        if bits >> col & 1 == 1 {
                            let px = x + (i as f32 * GLYPH + col as f32) * k;
                            let py = y + row as f32 * k;
                            if let Some(r) = Rect::from_xywh(
                                px - grow,
                                py - grow,
                                k + 2.0 * grow,
                                k + 2.0 * grow,
                            ) {
                                self.pix.fill_rect(r, &p, Transform::identity(), None);
                            }
                        }
                    }
                }
            }
        }
    }

    /// One legend swatch, `size` px, with its top left at (x, y).
    fn swatch(&mut self, sw: Swatch, x: f32, y: f32, size: f32) {
        let (cx, cy, r) = (x + size / 2.0, y + size / 2.0, size / 2.0 - 1.0);
        match sw {
            Swatch::Disk(c) => self.disk_px(cx, cy, r, Some(c), Some(([0, 0, 0], 1.0))),
            Swatch::Target(c) => self.disk_px(cx, cy, r - 1.0, Some(c), Some(([0, 0, 0], 2.0))),
            Swatch::Gateway => {
                let mut p = paint_of([0xee, 0xee, 0xee]);
                p.anti_alias = false;
                if let Some(rect) = Rect::from_xywh(x, y, size, size) {
                    self.pix.fill_rect(rect, &p, Transform::identity(), None);
                }
                let (x1, y1) = (x + size, y + size);
                self.line(
                    &[(x, y), (x1, y), (x1, y1), (x, y1), (x, y)],
                    [0x55, 0x55, 0x55],
                    1.5,
                    Some([3.0, 2.0]),
                );
            }
            Swatch::Found => self.disk_px(cx, cy, r - 1.0, None, Some((FOUND, 2.5))),
            Swatch::Knows => {
                self.disk_px(cx, cy, r, Some(NO_BEHAVIOUR), Some(([0, 0, 0], 1.0)));
                self.disk_px(
                    cx,
                    cy,
                    (r * 0.45).max(2.0),
                    Some([255, 255, 255]),
                    Some(([0, 0, 0], 1.0)),
                );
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
        [0xee, 0xee, 0xee],
        ROOM_LABEL,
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
    let arena_h = (scene.height * s + 2.0 * margin).round();
    // Under the arena: a line for the time, then the legend's rows.
    let k = text_scale(width);
    let line = GLYPH * k + 6.0;
    let items = if opts.labels {
        legend(meta)
    } else {
        Vec::new()
    };
    let (places, rows) = flow(&items, margin, width as f32 - 2.0 * margin, k);
    let footer = if opts.labels {
        line * (1 + rows) as f32 + 4.0
    } else {
        0.0
    };
    let height = ((arena_h + footer) as u32 + 6).clamp(16, 8192);
    let tps = meta.ticks_per_second.max(1) as f64;
    let end_s = ticks.last().map_or(0.0, |&t| t as f64 / tps);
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
            if opts.labels {
                let y0 = arena_h;
                let now = ticks[f] as f64 / tps;
                c.text(
                    &format!("t = {now:.1} s of {end_s:.1} s"),
                    margin,
                    y0,
                    k,
                    [0, 0, 0],
                    false,
                );
                let title = format!("{} in {}, seed {}", meta.graph, meta.world, meta.seed);
                let tw = text_width(&title, k);
                if tw + text_width("t = 00000.0 s of 00000.0 s", k) + 3.0 * margin < width as f32 {
                    c.text(
                        &title,
                        width as f32 - margin - tw,
                        y0,
                        k,
                        [0x55, 0x55, 0x55],
                        false,
                    );
                }
                for ((sw, name), &(x, row)) in items.iter().zip(&places) {
                    let y = y0 + line * (1 + row) as f32;
                    c.swatch(*sw, x, y, GLYPH * k + 2.0);
                    c.text(
                        name,
                        x + GLYPH * k + 6.0,
                        y + 1.0,
                        k,
                        [0x22, 0x22, 0x22],
                        false,
                    );
                }
            }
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
    if opts.labels {
        // The page's room names: centred at the top of each room, 6 px down.
        let k = if c.s * 0.3 >= 16.0 { 2.0 } else { 1.0 };
        for room in &scene.rooms {
            let r = room.rect;
            let x = c.x((r[0] + r[2]) / 2.0) - text_width(&room.name, k) / 2.0;
            let y = c.y(r[3]) + 6.0;
            c.text(&room.name, x, y, k, ROOM_LABEL, false);
        }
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
            c.text(
                &r.to_string(),
                x + rpx + 1.0,
                y - rpx - 8.0,
                1.0,
                [0, 0, 0],
                true,
            );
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
        if opts.labels {
            let below = y + (t[2] * c.s).max(6.0) + 3.0;
            c.text(
                "target",
                x - text_width("target", 1.0) / 2.0,
                below,
                1.0,
                [0, 0, 0],
                true,
            );
        }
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
    }

    #[test]
    fn the_legend_flows_into_rows_that_fit() {
        let items: Vec<(Swatch, String)> = (0..6)
            .map(|i| (Swatch::Disk([0; 3]), format!("behaviour{i}")))
            .collect();
        // Each entry: a 12 px swatch and 10 letters of 8 px, 16 px apart.
        let (at, rows) = flow(&items, 10.0, 300.0, 1.0);
        assert_eq!(rows, 3);
        assert_eq!(at[0], (10.0, 0));
        assert_eq!(at[1], (10.0 + 92.0 + 16.0, 0));
        assert_eq!(at[2], (10.0, 1));
        assert!(at.iter().all(|&(x, _)| x + 92.0 <= 310.0));
    }
}
