//! The replay viewer: one self-contained HTML page (script, style and data inside, nothing
//! fetched) that plays a recorded trial on a canvas.
//!
//! Size: the page keeps at most [`ROW_BUDGET`] robot-rows. A trial with more is decimated
//! as it is recorded: frames are kept every `stride` ticks, and when the budget fills, every
//! other kept frame is dropped and the stride doubles (the last tick is always kept). Every
//! value is then quantised to 16 bits (numbers over their column's own range, names as
//! indices), stored column by column with low and high bytes in separate planes (runs of
//! equal bytes, which deflate packs well), deflated with `miniz_oxide` (pure Rust) and
//! base64-encoded; the page inflates it with the browser's own `DecompressionStream`.

use std::collections::HashMap;
use std::fmt::Write;

use base64::Engine;
use serde::Serialize;

use crate::experiment::map::GraphMap;
use crate::experiment::trace::{self, Row, TickRows, TraceMeta};

/// Most robot-rows (robots x kept frames) a page holds.
pub const ROW_BUDGET: usize = 300_000;

const TEMPLATE: &str = include_str!("../../assets/viewer.html");

/// Kept frames of a trial, decimated to a row budget as they arrive.
#[derive(Debug, Clone)]
pub struct Frames {
    robots: usize,
    nc: usize,
    nb: usize,
    budget: usize,
    /// Ticks between kept frames.
    stride: u64,
    ticks: Vec<u64>,
    rows: Vec<Row>,
    concepts: Vec<f32>,
    belief: Vec<f32>,
    /// Per kept robot-row: the indices in `texts` of what it sent, heard and holds.
    text_rows: Vec<[u16; 3]>,
    /// Distinct texts of the kept rows, in order of first appearance (index 0 is "").
    texts: Texts,
    /// The latest tick seen, kept until [`Frames::finish`] in case it is not on the stride.
    last: Option<Pending>,
    /// Every tick seen (kept or not), with a digest of its robots' poses and behaviours:
    /// what [`first_divergence`] compares, so the tick it finds is exact at any stride.
    digests: Vec<(u64, u64)>,
}

/// One tick of every robot held back until [`Frames::finish`] (see [`Frames::last`]).
#[derive(Debug, Clone, Default)]
struct Pending {
    rows: Vec<Row>,
    concepts: Vec<f32>,
    belief: Vec<f32>,
    texts: Vec<trace::Texts>,
}

/// Distinct strings, each kept once: the page's dictionary of message and knowledge texts.
#[derive(Debug, Clone)]
struct Texts {
    list: Vec<String>,
    index: HashMap<String, u16>,
}

/// Most distinct texts a page keeps; later new ones all show [`TOO_MANY_TEXTS`].
pub const MAX_TEXTS: usize = 65_535;
/// The text shown instead of a new one once [`MAX_TEXTS`] are kept.
pub const TOO_MANY_TEXTS: &str =
    "(not kept: the page holds 65535 distinct texts; see the CSV trace)";

impl Texts {
    fn new() -> Texts {
        let mut t = Texts {
            list: Vec::new(),
            index: HashMap::new(),
        };
        t.intern("");
        t
    }

    fn intern(&mut self, s: &str) -> u16 {
        if let Some(&i) = self.index.get(s) {
            return i;
        }
        let s = if self.list.len() + 1 >= MAX_TEXTS {
            if let Some(&i) = self.index.get(TOO_MANY_TEXTS) {
                return i;
            }
            TOO_MANY_TEXTS
        } else {
            s
        };
        let i = self.list.len() as u16;
        self.list.push(s.to_string());
        self.index.insert(s.to_string(), i);
        i
    }
}

impl Frames {
    pub fn new(meta: &TraceMeta) -> Frames {
        Frames::with_budget(meta, ROW_BUDGET)
    }

    pub fn with_budget(meta: &TraceMeta, budget: usize) -> Frames {
        Frames {
            robots: meta.robots as usize,
            nc: meta.concepts.len(),
            nb: if meta.belief { meta.states.len() } else { 0 },
            budget: budget.max(2 * meta.robots as usize),
            stride: 1,
            ticks: Vec::new(),
            rows: Vec::new(),
            concepts: Vec::new(),
            belief: Vec::new(),
            text_rows: Vec::new(),
            texts: Texts::new(),
            last: None,
            digests: Vec::new(),
        }
    }

    /// Ticks between kept frames (before the last).
    pub fn stride(&self) -> u64 {
        self.stride
    }

    /// Takes one tick.
    pub fn push(&mut self, t: &TickRows) {
        let Some(first) = t.rows.first() else {
            return;
        };
        let tick = first.tick;
        self.digests.push((tick, digest(t.rows)));
        if tick % self.stride != 0 {
            let last = self.last.get_or_insert_with(Default::default);
            // Reuses the held strings' buffers: no allocation per tick once they have grown.
            last.texts.resize_with(t.texts.len(), Default::default);
            for (held, new) in last.texts.iter_mut().zip(t.texts) {
                held.clone_from(new);
            }
            last.rows.clear();
            last.rows.extend_from_slice(t.rows);
            last.concepts.clear();
            last.concepts.extend_from_slice(t.concepts);
            last.belief.clear();
            last.belief.extend_from_slice(t.belief);
            return;
        }
        self.last = None;
        self.keep_texts(t.rows.len(), t.texts);
        self.ticks.push(tick);
        self.rows.extend_from_slice(t.rows);
        self.concepts.extend_from_slice(t.concepts);
        self.belief.extend_from_slice(t.belief);
        if self.rows.len() + self.robots > self.budget {
            self.halve();
        }
    }

    /// Appends the text indices of one kept frame of `robots` rows.
    fn keep_texts(&mut self, robots: usize, texts: &[trace::Texts]) {
        for r in 0..robots {
            self.text_rows.push(match texts.get(r) {
                Some(x) => [
                    self.texts.intern(&x.sent),
                    self.texts.intern(&x.heard),
                    self.texts.intern(&x.knowledge),
                ],
                None => [0; 3],
            });
        }
    }

    /// Keeps the frames on twice the stride.
    fn halve(&mut self) {
        let stride = self.stride * 2;
        let (n, nc, nb) = (self.robots, self.nc, self.nb);
        let mut kept = 0;
        for f in 0..self.ticks.len() {
            if !self.ticks[f].is_multiple_of(stride) {
                continue;
            }
            self.ticks[kept] = self.ticks[f];
            self.rows.copy_within(f * n..(f + 1) * n, kept * n);
            self.text_rows.copy_within(f * n..(f + 1) * n, kept * n);
            self.concepts
                .copy_within(f * n * nc..(f + 1) * n * nc, kept * n * nc);
            self.belief
                .copy_within(f * n * nb..(f + 1) * n * nb, kept * n * nb);
            kept += 1;
        }
        self.ticks.truncate(kept);
        self.rows.truncate(kept * n);
        self.text_rows.truncate(kept * n);
        // The dropped frames' texts leave the dictionary too, so it holds only what is shown.
        let old = std::mem::replace(&mut self.texts, Texts::new());
        for t in self.text_rows.iter_mut().flatten() {
            *t = self.texts.intern(&old.list[*t as usize]);
        }
        self.concepts.truncate(kept * n * nc);
        self.belief.truncate(kept * n * nb);
        self.stride = stride;
    }

    /// Appends the last tick if it was not kept.
    pub fn finish(&mut self) {
        if let Some(Pending {
            rows,
            concepts: c,
            belief: b,
            texts: t,
        }) = self.last.take()
        {
            self.keep_texts(rows.len(), &t);
            self.ticks.push(rows[0].tick);
            self.rows.extend(rows);
            self.concepts.extend(c);
            self.belief.extend(b);
        }
    }

    /// The kept frames' ticks.
    pub fn ticks(&self) -> &[u64] {
        &self.ticks
    }

    /// The kept rows, frame by frame (`robots()` rows a frame).
    pub fn rows(&self) -> &[Row] {
        &self.rows
    }

    pub fn robots(&self) -> usize {
        self.robots
    }

    /// Number of kept frames.
    pub fn len(&self) -> usize {
        self.ticks.len()
    }

    pub fn is_empty(&self) -> bool {
        self.ticks.is_empty()
    }
}

/// One column of the packed data, as the page decodes it.
#[derive(Debug, Serialize)]
struct Column {
    name: String,
    /// Value = `min + q * scale`; names and flags have min 0, scale 1.
    min: f64,
    scale: f64,
}

/// The data part of a page: column directory and the packed, compressed values.
#[derive(Debug, Serialize)]
struct Packed {
    frames: usize,
    robots: usize,
    ticks: Vec<u64>,
    stride: u64,
    columns: Vec<Column>,
    /// Deflated (raw) and base64-encoded bytes.
    data: String,
    /// Bytes before compression.
    raw_bytes: usize,
    /// The texts the `sent_text`, `heard_text` and `knowledge_text` columns index.
    texts: Vec<String>,
}

fn pack(frames: &Frames) -> Packed {
    let rows = &frames.rows;
    let r_count = rows.len();
    let mut columns = Vec::new();
    let mut bytes: Vec<u8> = Vec::new();
    let mut plane = |name: String, values: &mut dyn Iterator<Item = u16>, min: f64, scale: f64| {
        let start = bytes.len();
        bytes.resize(start + 2 * r_count, 0);
        for (i, q) in values.enumerate() {
            bytes[start + i] = q as u8;
            bytes[start + r_count + i] = (q >> 8) as u8;
        }
        columns.push(Column { name, min, scale });
    };
    let mut quantised = |name: &str, get: &dyn Fn(usize) -> f32| {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for i in 0..r_count {
            let v = get(i) as f64;
            if v.is_finite() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        if !lo.is_finite() {
            (lo, hi) = (0.0, 0.0);
        }
        let scale = if hi > lo { (hi - lo) / 65534.0 } else { 1.0 };
        // NOTE: 65535 marks a non-finite value (NaN from a controller's arithmetic).
        let mut it = (0..r_count).map(|i| {
            let v = get(i) as f64;
            if v.is_finite() {
                (((v - lo) / scale).round() as i64).clamp(0, 65534) as u16
            } else {
                65535
            }
        });
        plane(name.to_string(), &mut it, lo, scale);
    };
    quantised("x", &|i| rows[i].x);
    quantised("y", &|i| rows[i].y);
    quantised("heading", &|i| rows[i].heading);
    quantised("left", &|i| rows[i].left);
    quantised("right", &|i| rows[i].right);
    for k in 0..8 {
        quantised(&format!("ps{k}"), &|i| rows[i].ir[k]);
    }
    for k in 0..3 {
        quantised(&format!("ground{k}"), &|i| rows[i].ground[k]);
    }
    let (nc, nb) = (frames.nc, frames.nb);
    for k in 0..nc {
        quantised(&format!("concept{k}"), &|i| frames.concepts[i * nc + k]);
    }
    for k in 0..nb {
        quantised(&format!("belief{k}"), &|i| frames.belief[i * nb + k]);
    }
    type Get<'a> = Box<dyn Fn(&Row) -> u16 + 'a>;
    let raw: [(&str, Get); 7] = [
        ("behaviour", Box::new(|r| r.behaviour)),
        ("estimate", Box::new(|r| r.estimate)),
        ("room", Box::new(|r| r.room)),
        (
            "flags",
            Box::new(|r| u16::from(r.found) | u16::from(r.knows) << 1 | u16::from(r.sent) << 2),
        ),
        ("heard", Box::new(|r| r.heard)),
        ("sees_lo", Box::new(|r| r.sees as u16)),
        ("sees_hi", Box::new(|r| (r.sees >> 16) as u16)),
    ];
    for (name, get) in raw {
        plane(name.into(), &mut rows.iter().map(get), 0.0, 1.0);
    }
    for (k, name) in ["sent_text", "heard_text", "knowledge_text"]
        .into_iter()
        .enumerate()
    {
        plane(
            name.into(),
            &mut frames.text_rows.iter().map(|t| t[k]),
            0.0,
            1.0,
        );
    }
    let raw_bytes = bytes.len();
    let compressed = miniz_oxide::deflate::compress_to_vec(&bytes, 6);
    Packed {
        frames: frames.ticks.len(),
        robots: frames.robots,
        ticks: frames.ticks.clone(),
        stride: frames.stride,
        columns,
        data: base64::engine::general_purpose::STANDARD.encode(compressed),
        raw_bytes,
        texts: frames.texts.list.clone(),
    }
}

/// JSON safe inside a `<script>` element and as JavaScript source: every `<`, `>` and `&`
/// (no `</script>`, `<!--` or `-->` can occur) and the line separators U+2028 and U+2029
/// are written as `\uXXXX` escapes, which JSON reads back as the same characters.
pub fn script_json(v: &impl Serialize) -> String {
    let json = serde_json::to_string(v).unwrap_or_else(|_| "null".into());
    let mut out = String::with_capacity(json.len() + json.len() / 64);
    for c in json.chars() {
        match c {
            '<' => out.push_str("\\u003c"),
            '>' => out.push_str("\\u003e"),
            '&' => out.push_str("\\u0026"),
            '\u{2028}' => out.push_str("\\u2028"),
            '\u{2029}' => out.push_str("\\u2029"),
            c => out.push(c),
        }
    }
    out
}

/// What a page can show besides its trial.
#[derive(Debug, Default)]
pub struct Extras<'a> {
    /// The controller's map, drawn live (node `k` is concept column `k`).
    pub map: Option<&'a GraphMap>,
    /// `--watch`: the previous run (same seed), drawn beside this one.
    pub previous: Option<&'a Frames>,
}

/// A digest of one tick's poses and behaviours (FNV-1a over their bits).
fn digest(rows: &[Row]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |v: u32| {
        for b in v.to_le_bytes() {
            h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
        }
    };
    for r in rows {
        eat(r.x.to_bits());
        eat(r.y.to_bits());
        eat(r.heading.to_bits());
        eat(r.behaviour as u32);
    }
    h
}

/// The first tick both runs saw at which some robot's pose or behaviour differs, and the
/// last common tick before it. Every tick is compared (by digest), not only the kept
/// frames, so the tick is exact however the pages were decimated.
pub fn first_divergence(a: &Frames, b: &Frames) -> Option<(u64, u64)> {
    if a.robots != b.robots {
        return a.digests.first().map(|&(t, _)| (t, t));
    }
    let (mut i, mut j, mut before) = (0, 0, 0);
    let (da, db) = (&a.digests, &b.digests);
    while i < da.len() && j < db.len() {
        match da[i].0.cmp(&db[j].0) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => {
                if da[i].1 != db[j].1 {
                    return Some((da[i].0, before));
                }
                before = da[i].0;
                i += 1;
                j += 1;
            }
        }
    }
    // One run stopped earlier: they differ after the shorter one's end.
    let (la, lb) = (da.last().map(|d| d.0), db.last().map(|d| d.0));
    (la != lb).then(|| {
        let t = la.min(lb).unwrap_or(0);
        (t + 1, t)
    })
}

/// The page for `meta` with `frames` (None: the world alone). `reload` is the version token
/// `--watch` serves at `/version`; the page polls it when loaded over http.
pub fn html(meta: &TraceMeta, frames: Option<&Frames>, reload: Option<u64>) -> String {
    html_with(meta, frames, reload, &Extras::default())
}

/// [`html`] with the map and the previous run.
pub fn html_with(
    meta: &TraceMeta,
    frames: Option<&Frames>,
    reload: Option<u64>,
    extras: &Extras,
) -> String {
    let packed = frames.filter(|f| !f.is_empty()).map(pack);
    let previous = extras.previous.filter(|f| !f.is_empty());
    let diverge = match (frames, previous) {
        (Some(a), Some(b)) => first_divergence(a, b),
        _ => None,
    };
    let previous = previous.map(pack);
    let title = match &packed {
        Some(_) => format!("{} in {} — seed {}", meta.graph, meta.world, meta.seed),
        None => format!("world {}", meta.world),
    };
    let mut out =
        String::with_capacity(TEMPLATE.len() + packed.as_ref().map_or(0, |p| p.data.len()) + 4096);
    let body = TEMPLATE.replace("{{TITLE}}", &escape(&title)).replace(
        "{{RELOAD}}",
        &reload.map_or("null".into(), |v| v.to_string()),
    );
    // The data goes in last, by position, so no template marker can occur inside it.
    let Some((head, tail)) = body.split_once("{{DATA}}") else {
        return body;
    };
    let _ = write!(
        out,
        "{head}{{\"meta\":{},\"packed\":{},\"map\":{},\"previous\":{},\"diverge\":{}}}{tail}",
        script_json(meta),
        script_json(&packed),
        script_json(&extras.map),
        script_json(&previous),
        script_json(&diverge),
    );
    out
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::trace::Scene;

    fn meta(robots: u32) -> TraceMeta {
        let spec = crate::sim::testing::four_rooms_spec();
        let mut rng = crate::rng::derive(1, &[]);
        let world = crate::sim::World::build(&spec, robots as usize, &mut rng).unwrap();
        TraceMeta {
            format: crate::experiment::trace::FORMAT.into(),
            format_version: crate::experiment::trace::FORMAT_VERSION,
            fcmsim: "test".into(),
            sources: vec![],
            graph: "g".into(),
            world: "w".into(),
            layout: None,
            knowledge: None,
            seed: 1,
            robots,
            stop: "all found".into(),
            max_ticks: 0,
            ticks_per_second: 10,
            params: Default::default(),
            overrides: Default::default(),
            behaviours: vec!["walk".into()],
            states: vec![],
            concepts: vec!["c".into()],
            belief: false,
            observations: vec![],
            scene: Scene::of(&world, 0.035),
            ticks: 0,
            completed: false,
        }
    }

    fn feed(frames: &mut Frames, robots: usize, ticks: u64) {
        let mut rows = vec![Row::default(); robots];
        let mut concepts = vec![0.0; robots];
        let mut texts = vec![trace::Texts::default(); robots];
        for t in 0..ticks {
            for (r, row) in rows.iter_mut().enumerate() {
                row.tick = t;
                row.robot = r as u32;
                row.x = t as f32 * 0.01;
                concepts[r] = t as f32;
            }
            // The last robot sends a text of its own each tick; the others send none.
            texts[robots - 1].sent = format!("t{t}");
            frames.push(&TickRows {
                rows: &rows,
                concepts: &concepts,
                belief: &[],
                texts: &texts,
            });
        }
        frames.finish();
    }

    #[test]
    fn a_long_trial_is_decimated_to_the_budget_keeping_the_last_tick() {
        let m = meta(4);
        let mut frames = Frames::with_budget(&m, 1000);
        feed(&mut frames, 4, 10_001);
        assert!(frames.rows.len() <= 1000 + 4, "{}", frames.rows.len());
        // 10 001 ticks in at most 250 frames: every 64th tick (every 32nd would be 313 frames).
        assert_eq!(frames.stride(), 64);
        assert!(frames.ticks.windows(2).all(|w| w[0] < w[1]));
        assert!(frames.ticks[..frames.len() - 1].iter().all(|t| t % 64 == 0));
        assert_eq!(*frames.ticks.last().unwrap(), 10_000);
        // Rows and values moved with their frames.
        for (f, &t) in frames.ticks.iter().enumerate() {
            assert_eq!(frames.rows[f * 4 + 3].tick, t);
            assert_eq!(frames.concepts[f * 4 + 3], t as f32);
            let [sent, heard, _] = frames.text_rows[f * 4 + 3];
            assert_eq!(frames.texts.list[sent as usize], format!("t{t}"));
            assert_eq!((heard, frames.text_rows[f * 4][0]), (0, 0));
        }
        // The dictionary holds the kept frames' texts and the empty one, nothing dropped.
        assert_eq!(frames.texts.list.len(), frames.len() + 1);
    }

    #[test]
    fn the_first_divergence_is_exact_whatever_the_stride() {
        let m = meta(3);
        let (mut a, mut b) = (Frames::with_budget(&m, 60), Frames::with_budget(&m, 60));
        feed(&mut a, 3, 500);
        // The same run, but robot 1 turns at tick 123, between two kept frames.
        let mut rows = vec![Row::default(); 3];
        let concepts = vec![0.0; 3];
        let texts = vec![trace::Texts::default(); 3];
        for t in 0..500 {
            for (r, row) in rows.iter_mut().enumerate() {
                row.tick = t;
                row.robot = r as u32;
                row.x = t as f32 * 0.01;
                row.heading = if r == 1 && t >= 123 { 1.0 } else { 0.0 };
            }
            b.push(&TickRows {
                rows: &rows,
                concepts: &concepts,
                belief: &[],
                texts: &texts,
            });
        }
        b.finish();
        assert!(a.stride() > 8, "decimated: stride {}", a.stride());
        assert!(!b.ticks().contains(&123), "the tick is not a kept frame");
        assert_eq!(first_divergence(&a, &b), Some((123, 122)));
        assert_eq!(first_divergence(&a, &a.clone()), None);
    }

    #[test]
    fn the_text_dictionary_stops_at_its_limit_with_a_note() {
        let mut t = Texts::new();
        for i in 0..MAX_TEXTS + 10 {
            t.intern(&i.to_string());
        }
        assert_eq!(t.list.len(), MAX_TEXTS);
        assert_eq!(t.list.last().map(String::as_str), Some(TOO_MANY_TEXTS));
        assert_eq!(
            t.intern("0"),
            1,
            "texts kept before the limit keep their index"
        );
        assert_eq!(t.intern("a new one") as usize, MAX_TEXTS - 1);
    }

    #[test]
    fn a_short_trial_keeps_every_tick_and_the_page_carries_it() {
        let m = meta(2);
        let mut frames = Frames::new(&m);
        feed(&mut frames, 2, 50);
        assert_eq!((frames.len(), frames.stride()), (50, 1));
        let page = html(&m, Some(&frames), Some(3));
        assert!(page.contains("const RELOAD = 3;"));
        assert!(!page.contains("{{"), "every marker is filled");
        let packed = pack(&frames);
        // 16 quantised columns + 1 concept + 7 categorical + 3 texts, two bytes per row each.
        assert_eq!(packed.columns.len(), 27);
        assert_eq!(packed.raw_bytes, 27 * 2 * 100);
        let x = packed.columns.iter().find(|c| c.name == "x").unwrap();
        assert_eq!(x.min, 0.0);
        assert!((x.min + 65534.0 * x.scale - 0.49).abs() < 1e-6);
    }
}
