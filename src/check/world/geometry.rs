//! World lints that need the built geometry: the arena size limit, targets and start regions
//! the simulator could never place, gateways no robot can pass, and target rooms no gateway
//! chain reaches.
//!
//! NOTE: placement is judged on the spec [`lower`] hands the simulator (its walls, including
//! boxes and the boundary, its gateway paint, its start and target regions), with the
//! simulator's own rules ([`crate::sim::World::build_with`]): a sample region is empty when
//! `min + radius > max - radius`, exactly the simulator's test; otherwise a region is reported
//! only when it is *provably* covered by places the rule rejects. Each wall's rejected zone
//! (every point closer than the gap to the wall) is under-approximated by the wall grown by the
//! gap along x, and grown along y (a cross inside the rounded zone), so a reported region is
//! one where every candidate fails. A region the crosses do not cover may still be hard to
//! fill; [`super::lint_layout`]'s area estimate and the experiment's robot count cover that.

use std::collections::VecDeque;

use super::{
    DEFAULT_GATEWAY_WIDTH, Diagnostic, EPS, GatewayIr, PaintKind, PaintShape, Real, Rect,
    SharedEdge, Span, StartIr, TargetPlace, Vec2, Where, WorldIr, WorldSpec, arena_size, fmt_len,
    inside, lint, lower, overlap_area, shared_edge,
};
use crate::sim::params::EPUCK_RADIUS;
use crate::sim::world::{ROBOT_CLEARANCE, TARGET_WALL_CLEARANCE};

/// Largest arena side (m). The simulator's static grids have 0.5 m cells over the whole
/// arena, so this keeps each under 2000 x 2000 cells (tens of MB) per trial.
pub const ARENA_SIDE_LIMIT: Real = 1000.0;

/// At most this many obstacles are considered when proving a region covered; with more the
/// proof is not attempted (the lint stays silent rather than spend cubic time).
const COVER_LIMIT: usize = 64;

/// `r` grown by `by` along x, and along y: two rectangles inside the set of points closer than
/// `by` to `r`.
fn cross(r: Rect, by: Real) -> [Rect; 2] {
    [
        Rect {
            min: Vec2::new(r.min.x - by, r.min.y),
            max: Vec2::new(r.max.x + by, r.max.y),
        },
        Rect {
            min: Vec2::new(r.min.x, r.min.y - by),
            max: Vec2::new(r.max.x, r.max.y + by),
        },
    ]
}

/// Whether the union of `cover` provably covers `region` (up to boundaries of measure zero).
/// `false` when it does not, or when more than [`COVER_LIMIT`] rectangles meet the region.
fn covered(region: Rect, cover: &[Rect]) -> bool {
    let hits: Vec<Rect> = cover
        .iter()
        .filter(|c| {
            c.min.x < region.max.x
                && c.max.x > region.min.x
                && c.min.y < region.max.y
                && c.max.y > region.min.y
        })
        .map(|c| Rect {
            min: Vec2::new(c.min.x.max(region.min.x), c.min.y.max(region.min.y)),
            max: Vec2::new(c.max.x.min(region.max.x), c.max.y.min(region.max.y)),
        })
        .collect();
    if hits.is_empty() || hits.len() > COVER_LIMIT {
        return false;
    }
    let axis = |lo: Real, hi: Real, f: &dyn Fn(&Rect) -> (Real, Real)| {
        let mut v = vec![lo, hi];
        for h in &hits {
            let (a, b) = f(h);
            v.extend([a, b]);
        }
        v.sort_by(Real::total_cmp);
        v.dedup();
        v
    };
    let xs = axis(region.min.x, region.max.x, &|r| (r.min.x, r.max.x));
    let ys = axis(region.min.y, region.max.y, &|r| (r.min.y, r.max.y));
    // A degenerate region (a point or a segment) is covered when its centre is.
    let mids = |v: &[Real]| -> Vec<Real> {
        if v.len() == 1 {
            return vec![v[0]];
        }
        v.windows(2).map(|p| (p[0] + p[1]) / 2.0).collect()
    };
    for x in mids(&xs) {
        for y in mids(&ys) {
            let p = Vec2::new(x, y);
            if !hits.iter().any(|h| h.contains(p)) {
                return false;
            }
        }
    }
    true
}

/// The simulator's sample region for a centre kept `radius` inside `region`, if not empty.
fn sample_region(region: Rect, radius: Real) -> Option<Rect> {
    let lo = region.min + Vec2::splat(radius);
    let hi = region.max - Vec2::splat(radius);
    (lo.x <= hi.x && lo.y <= hi.y).then_some(Rect { min: lo, max: hi })
}

fn fmt_rect(r: Rect) -> String {
    format!("{} x {}", fmt_len(r.size().x), fmt_len(r.size().y))
}

/// The lints of this module, on a world whose earlier lints found no errors.
pub fn lint_geometry(w: &WorldIr, out: &mut Vec<Diagnostic>) {
    let spec = lower(w, None).spec;
    // `lower` appends the boxes after the boundary and room walls, in order.
    let first_box = spec.walls.len() - w.boxes.len();
    let gateway_paint: Vec<Rect> = spec
        .paint
        .iter()
        .filter_map(|p| match (p.kind, p.shape) {
            (PaintKind::Gateway, PaintShape::Rect(r)) => Some(r),
            _ => None,
        })
        .collect();
    lint_target(w, &spec, first_box, &gateway_paint, out);
    lint_start(w, &spec, first_box, out);
    lint_gateways(w, out);
}

/// The arena size limit, checked before anything is built from the world.
pub fn lint_arena(w: &WorldIr, out: &mut Vec<Diagnostic>) -> bool {
    let ok = w.size.x <= ARENA_SIDE_LIMIT && w.size.y <= ARENA_SIDE_LIMIT;
    if !ok {
        out.push(
            lint::ARENA_TOO_LARGE
                .at(
                    w.arena_span,
                    format!(
                        "the arena of `{}` is larger than {} a side",
                        w.name,
                        fmt_len(ARENA_SIDE_LIMIT)
                    ),
                )
                .with_label(arena_size(w))
                .with_help(format!(
                    "arenas are limited to {} x {} (the simulator's grids cover the whole arena)",
                    fmt_len(ARENA_SIDE_LIMIT),
                    fmt_len(ARENA_SIDE_LIMIT)
                )),
        );
    }
    ok
}

fn lint_target(
    w: &WorldIr,
    spec: &WorldSpec,
    first_box: usize,
    gateway_paint: &[Rect],
    out: &mut Vec<Diagnostic>,
) {
    let (Some(t), Some(ts)) = (&w.target, &spec.target) else {
        return;
    };
    match (t.place, ts.place) {
        (Where::Room(i), TargetPlace::Within(region)) => {
            let room = &w.rooms[i];
            let need = 2.0 * (t.radius + TARGET_WALL_CLEARANCE);
            let too_big = || {
                lint::TARGET_DOES_NOT_FIT
                    .at(
                        t.span,
                        format!(
                            "a target of radius {} does not fit in room `{}`",
                            fmt_len(t.radius),
                            room.name
                        ),
                    )
                    .with_secondary(room.span, format!("`{}` is here", room.name))
            };
            let Some(sample) = sample_region(region, t.radius) else {
                out.push(
                    too_big()
                        .with_label(format!(
                            "the disk and the {} it keeps from walls need {} each way",
                            fmt_len(TARGET_WALL_CLEARANCE),
                            fmt_len(need)
                        ))
                        .with_help("use a smaller radius or a larger room"),
                );
                return;
            };
            let gap = t.radius + TARGET_WALL_CLEARANCE;
            let mut cover: Vec<Rect> = spec.walls.iter().flat_map(|r| cross(*r, gap)).collect();
            cover.extend(gateway_paint.iter().flat_map(|r| cross(*r, t.radius)));
            if covered(sample, &cover) {
                let mut d = too_big().with_label(format!(
                    "walls and boxes leave no place for its centre (the disk keeps {} from every wall)",
                    fmt_len(TARGET_WALL_CLEARANCE)
                ));
                for (k, (_, span)) in w.boxes.iter().enumerate() {
                    if covered(sample, &cross(spec.walls[first_box + k], gap)) {
                        d = d.with_secondary(*span, "this box fills the room");
                    }
                }
                out.push(d.with_help("use a smaller radius, a larger room or fewer boxes"));
            }
        }
        (Where::At(p), _) => {
            let disk = Rect {
                min: p - Vec2::splat(t.radius),
                max: p + Vec2::splat(t.radius),
            };
            let arena = Rect::from_corner_size(Vec2::ZERO, w.size);
            // A disk inside a box or wall is under solid matter: no ground sensor, which
            // rides inside a robot's body, can ever be over it.
            let under = spec.walls.iter().position(|r| inside(*r, disk));
            if let Some(k) = under.filter(|_| inside(arena, disk)) {
                let mut d = lint::TARGET_DOES_NOT_FIT
                    .at(t.span, "the target lies under a wall or box")
                    .with_label("no robot can drive over it");
                if k >= first_box {
                    d = d.with_secondary(w.boxes[k - first_box].1, "this box covers it");
                }
                out.push(d.with_help("move the target or the box"));
                return;
            }
            // Outside the arena is `object-outside-room` already.
            if inside(arena, disk)
                && !w.rooms.is_empty()
                && !w.rooms.iter().any(|r| inside(r.rect, disk))
            {
                out.push(
                    lint::TARGET_DOES_NOT_FIT
                        .at(t.span, "the target is in no room")
                        .with_label(format!(
                            "the disk of radius {} around ({}, {}) lies in no room",
                            fmt_len(t.radius),
                            fmt_len(p.x),
                            fmt_len(p.y)
                        ))
                        .with_help("move the target into a room, or write `target in ROOM`"),
                );
            }
        }
        _ => {}
    }
}

fn lint_start(w: &WorldIr, spec: &WorldSpec, first_box: usize, out: &mut Vec<Diagnostic>) {
    // The start statement, or what the start defaults to (the first room), or the world.
    let at = w.start_span.unwrap_or(match w.start {
        StartIr::Default if !w.rooms.is_empty() => w.rooms[0].span,
        _ => w.span,
    });
    let r = EPUCK_RADIUS;
    let Some(sample) = sample_region(spec.start, r) else {
        out.push(
            lint::START_BLOCKED
                .at(at, "the start region is too small for an e-puck")
                .with_label(format!(
                    "the region is {}; a robot's centre is kept {} inside it",
                    fmt_rect(spec.start),
                    fmt_len(r)
                ))
                .with_help("give the region a size of at least 0.07 m x 0.07 m"),
        );
        return;
    };
    let gap = r + ROBOT_CLEARANCE;
    for (k, (_, span)) in w.boxes.iter().enumerate() {
        if covered(sample, &cross(spec.walls[first_box + k], gap)) {
            let mut d = lint::START_BLOCKED
                .at(*span, "this box covers the whole start region")
                .with_label("no robot can be placed beside it");
            if w.start_span.is_some() || matches!(w.start, StartIr::Default) {
                d = d.with_secondary(at, "robots start here");
            }
            out.push(d.with_help("move or shrink the box, or start the robots elsewhere"));
            return;
        }
    }
    let cover: Vec<Rect> = spec.walls.iter().flat_map(|x| cross(*x, gap)).collect();
    if covered(sample, &cover) {
        out.push(
            lint::START_BLOCKED
                .at(at, "walls and boxes leave no place to start a robot")
                .with_label(format!(
                    "a robot's centre keeps {} from every wall and box",
                    fmt_len(gap)
                ))
                .with_help("move the start region, or the boxes in it"),
        );
    }
}

/// The along-wall interval of a gateway's gap, as [`room_walls`] cuts it.
fn gap_interval(e: SharedEdge, width: Real) -> (Real, Real) {
    let centre = (e.from + e.to) / 2.0;
    (centre - width / 2.0, centre + width / 2.0)
}

/// Removes `(a, b)` from every interval of `free`.
fn remove(free: Vec<(Real, Real)>, a: Real, b: Real) -> Vec<(Real, Real)> {
    let mut out = Vec::new();
    for (x, y) in free {
        if b <= x || a >= y {
            out.push((x, y));
            continue;
        }
        if a > x {
            out.push((x, a));
        }
        if b < y {
            out.push((b, y));
        }
    }
    out
}

/// Why no e-puck passes a gateway, if none can.
enum Closed {
    Narrow,
    /// By the boxes with these indices (one alone, or several together).
    Boxes(Vec<usize>),
}

/// Whether an e-puck can cross gateway `g`. Its centre must cross the wall's line at some
/// point `s` along it, `r` clear of the gap's ends; a box rules out every `s` where it meets
/// the robot's body there (tested on the body's two diameters, so a reported closure is
/// certain).
fn closed(w: &WorldIr, g: &GatewayIr, e: SharedEdge) -> Option<Closed> {
    let r = EPUCK_RADIUS;
    let (a, b) = gap_interval(e, g.width);
    if a + r >= b - r {
        return Some(Closed::Narrow);
    }
    let along = |p: Vec2| if e.vertical { p.y } else { p.x };
    let across = |p: Vec2| if e.vertical { p.x } else { p.y };
    let blocked_by = |rect: Rect| -> Option<(Real, Real)> {
        let (c0, c1) = (across(rect.min), across(rect.max));
        let (l0, l1) = (along(rect.min), along(rect.max));
        if c0 <= e.at && e.at <= c1 {
            Some((l0 - r, l1 + r))
        } else if c0 < e.at + r && c1 > e.at - r {
            Some((l0, l1))
        } else {
            None
        }
    };
    let free = vec![(a + r, b - r)];
    let mut by = Vec::new();
    let mut rest = free.clone();
    for (k, (rect, _)) in w.boxes.iter().enumerate() {
        let Some((x, y)) = blocked_by(*rect) else {
            continue;
        };
        if x >= b - r || y <= a + r {
            continue;
        }
        if remove(free.clone(), x, y).is_empty() {
            return Some(Closed::Boxes(vec![k]));
        }
        by.push(k);
        rest = remove(rest, x, y);
    }
    (rest.is_empty() && !by.is_empty()).then_some(Closed::Boxes(by))
}

fn lint_gateways(w: &WorldIr, out: &mut Vec<Diagnostic>) {
    let pair = |g: &GatewayIr| (g.a.min(g.b), g.a.max(g.b));
    let mut open = vec![false; w.gateways.len()];
    let mut first_of: std::collections::BTreeMap<(usize, usize), Span> = Default::default();
    for (i, g) in w.gateways.iter().enumerate() {
        let (na, nb) = (&w.rooms[g.a].name, &w.rooms[g.b].name);
        let first = *first_of.entry(pair(g)).or_insert(g.span);
        if first != g.span {
            out.push(
                lint::DUPLICATE_GATEWAY
                    .at(g.span, format!("`{na}` and `{nb}` already have a gateway"))
                    .with_label("second gateway between the same rooms")
                    .with_secondary(first, "first one")
                    .with_help("remove this one; both would cut the same gap"),
            );
            continue;
        }
        let Some(e) = shared_edge(w.rooms[g.a].rect, w.rooms[g.b].rect) else {
            continue;
        };
        match closed(w, g, e) {
            None => open[i] = true,
            Some(Closed::Narrow) => out.push(
                lint::GATEWAY_BLOCKED
                    .at(
                        g.span,
                        format!("gateway `{na} - {nb}` is narrower than an e-puck"),
                    )
                    .with_label(format!(
                        "{} wide; an e-puck is {} across",
                        fmt_len(g.width),
                        fmt_len(2.0 * EPUCK_RADIUS)
                    ))
                    .with_help("widen it (the default is 1 m)"),
            ),
            Some(Closed::Boxes(boxes)) => {
                let at = w.boxes[boxes[0]].1;
                let mut d = lint::GATEWAY_BLOCKED
                    .at(
                        at,
                        if boxes.len() == 1 {
                            format!("this box closes gateway `{na} - {nb}`")
                        } else {
                            format!("these boxes close gateway `{na} - {nb}`")
                        },
                    )
                    .with_label("no e-puck can pass it")
                    .with_secondary(g.span, "the gateway");
                for &k in &boxes[1..] {
                    d = d.with_secondary(w.boxes[k].1, "and this box");
                }
                out.push(d.with_help("move the box out of the gap"));
            }
        }
    }
    reachability(w, &open, out);
}

/// Rooms reachable from `from` through gateways with `open[i]`.
fn reach(w: &WorldIr, open: &[bool], from: &[usize]) -> Vec<bool> {
    let mut next_to: Vec<Vec<usize>> = vec![Vec::new(); w.rooms.len()];
    for (g, _) in w.gateways.iter().zip(open).filter(|(_, o)| **o) {
        next_to[g.a].push(g.b);
        next_to[g.b].push(g.a);
    }
    let mut seen = vec![false; w.rooms.len()];
    let mut queue: VecDeque<usize> = VecDeque::new();
    for &s in from {
        if !seen[s] {
            seen[s] = true;
            queue.push_back(s);
        }
    }
    while let Some(x) = queue.pop_front() {
        for &next in &next_to[x] {
            if !seen[next] {
                seen[next] = true;
                queue.push_back(next);
            }
        }
    }
    seen
}

fn reachability(w: &WorldIr, open: &[bool], out: &mut Vec<Diagnostic>) {
    let Some(t) = &w.target else { return };
    let target = match t.place {
        Where::Room(i) => Some(i),
        Where::At(p) => w.rooms.iter().position(|r| r.rect.contains(p)),
    };
    let Some(target) = target else { return };
    let start: Vec<usize> = match w.start {
        StartIr::Default | StartIr::Room(_) if w.rooms.is_empty() => Vec::new(),
        StartIr::Default => vec![0],
        StartIr::Room(i) => vec![i],
        StartIr::Anywhere => (0..w.rooms.len()).collect(),
        StartIr::Rect(r, _) => w
            .rooms
            .iter()
            .enumerate()
            .filter(|(_, room)| overlap_area(room.rect, r) > 0.0 || room.rect.contains(r.min))
            .map(|(i, _)| i)
            .collect(),
    };
    if start.is_empty() {
        return;
    }
    let reached = reach(w, open, &start);
    if reached[target] {
        return;
    }
    let names = |set: &[bool]| -> Vec<String> {
        w.rooms
            .iter()
            .zip(set)
            .filter(|(_, s)| **s)
            .map(|(r, _)| format!("`{}`", r.name))
            .collect()
    };
    let from: Vec<String> = start
        .iter()
        .map(|&i| format!("`{}`", w.rooms[i].name))
        .collect();
    let mut d = lint::UNREACHABLE_TARGET
        .at(
            t.span,
            format!(
                "no robot can reach the target room `{}` from the start",
                w.rooms[target].name
            ),
        )
        .with_label(format!(
            "no chain of passable gateways leads here from {}",
            from.join(", ")
        ));
    if let Some(s) = w.start_span {
        d = d.with_secondary(s, "robots start here");
    }
    // A closed gateway that would lead on, else a gateway that would join the start's rooms
    // to the target's, if two such rooms share a wall long enough for a default gateway.
    let near_target = reach(w, open, &[target]);
    let joins =
        |g: &GatewayIr| (reached[g.a] && near_target[g.b]) || (reached[g.b] && near_target[g.a]);
    let closed = w
        .gateways
        .iter()
        .zip(open)
        .find(|(g, o)| !**o && joins(g))
        .map(|(g, _)| (&w.rooms[g.a].name, &w.rooms[g.b].name));
    let joined = |i: usize, j: usize| {
        w.gateways
            .iter()
            .any(|g| (g.a, g.b) == (i, j) || (g.a, g.b) == (j, i))
    };
    let suggestion = w.rooms.iter().enumerate().find_map(|(i, a)| {
        if !reached[i] {
            return None;
        }
        w.rooms.iter().enumerate().find_map(|(j, b)| {
            let fits = shared_edge(a.rect, b.rect)
                .is_some_and(|e| e.to - e.from + EPS >= DEFAULT_GATEWAY_WIDTH);
            (near_target[j] && fits && !joined(i, j))
                .then(|| format!("`gateway {} - {}`", a.name, b.name))
        })
    });
    let only = names(&reached).join(", ");
    let help = match (closed, suggestion) {
        (Some((a, b)), _) => format!(
            "robots can reach only {only}; gateway `{a} - {b}` would lead on, but no e-puck can pass it"
        ),
        (None, Some(g)) => format!("robots can reach only {only}; add a gateway, e.g. {g}"),
        (None, None) => {
            format!("robots can reach only {only}; connect the target's room by gateways")
        }
    };
    out.push(d.with_help(help));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check::world::*;

    fn rect(x0: Real, y0: Real, x1: Real, y1: Real) -> Rect {
        Rect {
            min: Vec2::new(x0, y0),
            max: Vec2::new(x1, y1),
        }
    }

    #[test]
    fn coverage_is_exact_on_rectangles() {
        let region = rect(0.0, 0.0, 2.0, 2.0);
        assert!(covered(region, &[rect(-1.0, -1.0, 3.0, 3.0)]));
        assert!(covered(
            region,
            &[rect(0.0, 0.0, 1.0, 2.0), rect(1.0, 0.0, 2.0, 2.0)]
        ));
        // A 0.1 m hole in the middle.
        assert!(!covered(
            region,
            &[
                rect(0.0, 0.0, 0.95, 2.0),
                rect(1.05, 0.0, 2.0, 2.0),
                rect(0.0, 0.0, 2.0, 0.95),
            ]
        ));
        assert!(!covered(region, &[]));
        // A point is covered when a rectangle contains it.
        let point = rect(1.0, 1.0, 1.0, 1.0);
        assert!(covered(point, &[rect(0.5, 0.5, 1.5, 1.5)]));
        assert!(!covered(point, &[rect(1.5, 0.5, 2.5, 1.5)]));
    }

    #[test]
    fn a_cross_lies_inside_the_rounded_zone() {
        // Every corner of both rectangles of the cross is within `by` of the wall.
        let wall = rect(1.0, 1.0, 2.0, 3.0);
        let by = 0.3;
        for c in cross(wall, by) {
            for p in [
                c.min,
                c.max,
                Vec2::new(c.min.x, c.max.y),
                Vec2::new(c.max.x, c.min.y),
            ] {
                let q = Vec2::new(p.x.clamp(1.0, 2.0), p.y.clamp(1.0, 3.0));
                assert!((p - q).length() <= by + 1e-6, "{p:?}");
            }
        }
    }

    fn sp() -> Span {
        Span::new(crate::diag::FileId(0), 0, 1)
    }

    /// Rooms `A | B | C` in a row, B `width` wide between two 3 m rooms, 3 m tall, joined
    /// by 1 m gateways.
    fn row(width: Real) -> WorldIr {
        let room = |name: &str, x: Real, w: Real| RoomIr {
            name: name.into(),
            rect: Rect::from_corner_size(Vec2::new(x, 0.0), Vec2::new(w, 3.0)),
            span: sp(),
        };
        let gw = |a, b| GatewayIr {
            a,
            b,
            width: 1.0,
            rgb: [0, 0, 0],
            span: sp(),
        };
        WorldIr {
            name: "row".into(),
            span: sp(),
            arena_span: sp(),
            size: Vec2::new(6.0 + width, 3.0),
            wall: 0.05,
            rooms: vec![
                room("A", 0.0, 3.0),
                room("B", 3.0, width),
                room("C", 3.0 + width, 3.0),
            ],
            gateways: vec![gw(0, 1), gw(1, 2)],
            boxes: vec![],
            target: None,
            start: StartIr::Room(0),
            start_span: Some(sp()),
        }
    }

    fn codes(w: &WorldIr) -> Vec<&'static str> {
        let mut out = Vec::new();
        lint_world(w, &mut out);
        out.iter().map(|d| d.code).collect()
    }

    /// Whether the simulator builds `w` for `robots` robots with each of a few seeds.
    fn builds(w: &WorldIr, robots: usize) -> Vec<bool> {
        let spec = lower(w, None).spec;
        (0..3)
            .map(|seed| {
                let mut rng = crate::rng::derive(seed, &[1]);
                crate::sim::World::build(&spec, robots, &mut rng).is_ok()
            })
            .collect()
    }

    #[test]
    fn the_target_lint_agrees_with_the_simulator() {
        // A disk of radius 0.3 m needs 0.8 m of floor; B's floor is its width less a wall.
        let mut seen = Vec::new();
        for width in [0.5, 0.8, 0.84, 0.86, 0.9, 1.2] {
            let mut w = row(width);
            w.target = Some(TargetIr {
                place: Where::Room(1),
                radius: 0.3,
                rgb: [255, 0, 0],
                span: sp(),
            });
            let lint = codes(&w).contains(&"target-does-not-fit");
            seen.push(lint);
            let built = builds(&w, 1);
            assert_eq!(
                built,
                vec![!lint; 3],
                "width {width}: lint {lint}, built {built:?}"
            );
        }
        assert!(seen.contains(&true) && seen.contains(&false), "{seen:?}");
        // A box over B less a strip: the strip holds the disk once it is wide enough.
        let mut seen = Vec::new();
        for strip in [0.0, 0.5, 0.9] {
            let mut w = row(3.0);
            w.target = Some(TargetIr {
                place: Where::Room(1),
                radius: 0.1,
                rgb: [255, 0, 0],
                span: sp(),
            });
            w.boxes.push((
                Rect {
                    min: Vec2::new(3.0 + strip, 0.0),
                    max: Vec2::new(6.0, 3.0),
                },
                sp(),
            ));
            let lint = codes(&w).contains(&"target-does-not-fit");
            seen.push(lint);
            let built = builds(&w, 1);
            assert_eq!(
                built,
                vec![!lint; 3],
                "strip {strip}: lint {lint}, built {built:?}"
            );
        }
        assert!(seen.contains(&true) && seen.contains(&false), "{seen:?}");
    }

    #[test]
    fn the_start_lint_agrees_with_the_simulator() {
        // A point start `d` from the wall face between A and B (at x = 3 - 0.025): a robot's
        // centre keeps 0.045 m from every wall.
        let mut seen = Vec::new();
        for d in [0.0, 0.03, 0.044, 0.046, 0.1] {
            let mut w = row(3.0);
            let p = Vec2::new(3.0 - 0.025 - d, 2.5);
            w.start = StartIr::Rect(Rect { min: p, max: p }, sp());
            let lint = codes(&w).contains(&"start-blocked");
            seen.push(lint);
            let built = builds(&w, 1);
            assert_eq!(built, vec![!lint; 3], "d {d}: lint {lint}, built {built:?}");
        }
        assert!(seen.contains(&true) && seen.contains(&false), "{seen:?}");
        // A box over the start room but a strip along its left wall.
        let mut seen = Vec::new();
        for strip in [0.0, 0.05, 0.3] {
            let mut w = row(3.0);
            w.boxes.push((
                Rect {
                    min: Vec2::new(strip, 0.0),
                    max: Vec2::new(3.0, 3.0),
                },
                sp(),
            ));
            let lint = codes(&w).contains(&"start-blocked");
            seen.push(lint);
            let built = builds(&w, 1);
            assert_eq!(
                built,
                vec![!lint; 3],
                "strip {strip}: lint {lint}, built {built:?}"
            );
        }
        assert!(seen.contains(&true) && seen.contains(&false), "{seen:?}");
    }

    #[test]
    fn reachability_follows_open_gateways() {
        let mut w = row(3.0);
        w.target = Some(TargetIr {
            place: Where::Room(2),
            radius: 0.1,
            rgb: [255, 0, 0],
            span: sp(),
        });
        assert!(codes(&w).is_empty(), "{:?}", codes(&w));
        w.gateways.pop();
        assert_eq!(codes(&w), ["unreachable-target"]);
        // Started anywhere, some robots start in C.
        w.start = StartIr::Anywhere;
        assert!(codes(&w).is_empty());
        // A box standing in the A - B gap closes it; one beside it does not.
        let mut w = row(3.0);
        w.target = Some(TargetIr {
            place: Where::Room(1),
            radius: 0.1,
            rgb: [255, 0, 0],
            span: sp(),
        });
        let gap_box = |y0: Real, y1: Real| {
            (
                Rect {
                    min: Vec2::new(2.9, y0),
                    max: Vec2::new(3.1, y1),
                },
                sp(),
            )
        };
        w.boxes.push(gap_box(0.9, 2.1));
        assert_eq!(codes(&w), ["gateway-blocked", "unreachable-target"]);
        w.boxes[0] = gap_box(0.9, 1.8);
        assert!(codes(&w).is_empty(), "{:?}", codes(&w));
    }

    #[test]
    fn sample_regions_follow_the_simulator() {
        assert!(sample_region(rect(0.0, 0.0, 0.08, 0.08), 0.035).is_some());
        assert!(sample_region(rect(0.0, 0.0, 0.069, 1.0), 0.035).is_none());
    }
}
