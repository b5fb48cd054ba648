//! The world and layout lints: rooms that overlap, gateways between rooms that do not
//! touch, objects outside their room, start regions too small for the swarm.

use super::{
    CountIr, Diagnostic, EPS, LayoutIr, ROBOT_RADIUS, RandomIr, Real, Rect, Severity, StartIr,
    Vec2, Where, WorldIr, lint, lint_arena, lint_geometry, names,
};

pub(super) fn shrink(r: Rect, by: Real) -> Rect {
    let by = by.min(r.size().x / 2.0).min(r.size().y / 2.0).max(0.0);
    Rect {
        min: r.min + Vec2::new(by, by),
        max: r.max - Vec2::new(by, by),
    }
}

pub(super) fn inside(outer: Rect, inner: Rect) -> bool {
    inner.min.x >= outer.min.x - EPS
        && inner.min.y >= outer.min.y - EPS
        && inner.max.x <= outer.max.x + EPS
        && inner.max.y <= outer.max.y + EPS
}

pub(super) fn overlap_area(a: Rect, b: Rect) -> Real {
    let w = a.max.x.min(b.max.x) - a.min.x.max(b.min.x);
    let h = a.max.y.min(b.max.y) - a.min.y.max(b.min.y);
    if w > EPS && h > EPS { w * h } else { 0.0 }
}

pub(super) fn fmt_len(x: Real) -> String {
    format!("{} m", (x * 1000.0).round() / 1000.0)
}

/// The label of a diagnostic on something outside the arena of `w`.
pub(super) fn arena_size(w: &WorldIr) -> String {
    format!("the arena is {} x {}", fmt_len(w.size.x), fmt_len(w.size.y))
}

/// A straight line of the floor plan: `vertical` at `x = at`, or horizontal at `y = at`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SharedEdge {
    pub vertical: bool,
    pub at: Real,
    /// Extent along the line.
    pub from: Real,
    pub to: Real,
}

/// The part of their boundaries two rooms share, if it has positive length.
pub fn shared_edge(a: Rect, b: Rect) -> Option<SharedEdge> {
    let vertical = [(a.max.x, b.min.x), (b.max.x, a.min.x)]
        .into_iter()
        .find(|(p, q)| (p - q).abs() < EPS)
        .map(|(p, _)| (true, p, a.min.y.max(b.min.y), a.max.y.min(b.max.y)));
    let horizontal = [(a.max.y, b.min.y), (b.max.y, a.min.y)]
        .into_iter()
        .find(|(p, q)| (p - q).abs() < EPS)
        .map(|(p, _)| (false, p, a.min.x.max(b.min.x), a.max.x.min(b.max.x)));
    vertical
        .into_iter()
        .chain(horizontal)
        .find(|&(_, _, from, to)| to - from > EPS)
        .map(|(vertical, at, from, to)| SharedEdge {
            vertical,
            at,
            from,
            to,
        })
}

/// Geometry lints of a world.
pub fn lint_world(w: &WorldIr, out: &mut Vec<Diagnostic>) {
    let errors = out.iter().filter(|d| d.is_error()).count();
    let arena_ok = lint_arena(w, out);
    lint_shapes(w, out);
    // Placement and reachability are judged on a world whose rooms, gateways and regions
    // are sound; on a broken one they would mostly repeat its errors.
    if arena_ok && out.iter().filter(|d| d.is_error()).count() == errors {
        lint_geometry(w, out);
    }
}

/// A warning at each box that straddles a room's wall (so that it lies in no room): naming
/// the wall, and where to move the box to have it inside the room that holds most of it.
fn lint_boxes(w: &WorldIr, out: &mut Vec<Diagnostic>) {
    if w.boxes.is_empty() {
        return;
    }
    let (walls, _) = super::walls::room_walls(w);
    for &(b, span) in &w.boxes {
        let size = b.size();
        if w.rooms.is_empty()
            || size.x <= 0.0
            || size.y <= 0.0
            || w.rooms.iter().any(|r| inside(r.rect, b))
        {
            continue;
        }
        // The first room edge the box crosses: (vertical, at, from, to, room, side).
        let mut crossed = None;
        for (i, r) in w.rooms.iter().enumerate() {
            let edges = [
                (true, r.rect.min.x, r.rect.min.y, r.rect.max.y, "west"),
                (true, r.rect.max.x, r.rect.min.y, r.rect.max.y, "east"),
                (false, r.rect.min.y, r.rect.min.x, r.rect.max.x, "south"),
                (false, r.rect.max.y, r.rect.min.x, r.rect.max.x, "north"),
            ];
            for (vertical, at, from, to, side) in edges {
                let (across, along) = if vertical {
                    ((b.min.x, b.max.x), (b.min.y, b.max.y))
                } else {
                    ((b.min.y, b.max.y), (b.min.x, b.max.x))
                };
                if across.0 < at - EPS
                    && across.1 > at + EPS
                    && along.1.min(to) - along.0.max(from) > EPS
                {
                    crossed.get_or_insert((vertical, at, i, side));
                }
            }
        }
        let Some((vertical, at, i, side)) = crossed else {
            continue;
        };
        // Across a gateway's opening there is no wall: a box there blocks the gateway, which
        // `gateway-blocked` and `unreachable-target` tell. Only a box on the wall itself,
        // wall all along where it crosses the edge, is told here.
        let (lo, hi) = if vertical {
            (b.min.y, b.max.y)
        } else {
            (b.min.x, b.max.x)
        };
        let on_wall = |t: Real| {
            let p = if vertical {
                Vec2::new(at, t)
            } else {
                Vec2::new(t, at)
            };
            walls.iter().any(|r| {
                p.x >= r.min.x - EPS
                    && p.x <= r.max.x + EPS
                    && p.y >= r.min.y - EPS
                    && p.y <= r.max.y + EPS
            })
        };
        if !(0..=10).all(|k| on_wall(lo + (hi - lo) * k as Real / 10.0)) {
            continue;
        }
        let other = w.rooms.iter().enumerate().find(|&(j, r)| {
            j != i
                && shared_edge(w.rooms[i].rect, r.rect)
                    .is_some_and(|e| e.vertical == vertical && (e.at - at).abs() < EPS)
        });
        let axis = if vertical { "x" } else { "y" };
        let wall = match other {
            Some((_, o)) => format!(
                "the wall between `{}` and `{}` ({axis} = {})",
                w.rooms[i].name,
                o.name,
                fmt_len(at)
            ),
            None => format!(
                "the {side} wall of `{}` ({axis} = {})",
                w.rooms[i].name,
                fmt_len(at)
            ),
        };
        // Into the room that holds most of it, clear of its walls' half thickness.
        let home = w
            .rooms
            .iter()
            .max_by(|a, c| {
                overlap_area(a.rect, b)
                    .partial_cmp(&overlap_area(c.rect, b))
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
            .unwrap_or(&w.rooms[i]);
        let room = shrink(home.rect, w.wall / 2.0);
        let help = if size.x <= room.size().x && size.y <= room.size().y {
            let x = b.min.x.clamp(room.min.x, room.max.x - size.x);
            let y = b.min.y.clamp(room.min.y, room.max.y - size.y);
            format!(
                "move it to ({}, {}) to have it inside `{}`, or make it smaller",
                fmt_len(round3(x)),
                fmt_len(round3(y)),
                home.name
            )
        } else {
            format!("it is larger than `{}`: make it smaller", home.name)
        };
        out.push(
            lint::OBJECT_OUTSIDE_ROOM
                .with_severity(
                    Severity::Warning,
                    span,
                    format!("this box straddles {wall}: it belongs to no room"),
                )
                .with_label("across the wall")
                .with_help(help),
        );
    }
}

/// Rooms, boxes, gateways, target and start against the arena and each other.
fn lint_shapes(w: &WorldIr, out: &mut Vec<Diagnostic>) {
    lint_boxes(w, out);
    let arena = Rect::from_corner_size(Vec2::ZERO, w.size);
    for room in &w.rooms {
        if room.rect.size().x <= 0.0 || room.rect.size().y <= 0.0 {
            out.push(
                names::BAD_VALUE
                    .at(room.span, format!("room `{}` has no area", room.name))
                    .with_label("width and height must be positive"),
            );
        } else if !inside(arena, room.rect) {
            out.push(
                lint::OVERLAPPING_ROOMS
                    .at(
                        room.span,
                        format!("room `{}` reaches outside the arena", room.name),
                    )
                    .with_label(arena_size(w)),
            );
        }
    }
    for (i, a) in w.rooms.iter().enumerate() {
        for b in &w.rooms[i + 1..] {
            let area = overlap_area(a.rect, b.rect);
            if area > 0.0 {
                out.push(
                    lint::OVERLAPPING_ROOMS
                        .at(
                            b.span,
                            format!("rooms `{}` and `{}` overlap", a.name, b.name),
                        )
                        .with_label(format!("overlaps `{}` by {} m²", a.name, round3(area)))
                        .with_secondary(a.span, format!("`{}` is here", a.name))
                        .with_help("rooms may share edges but not floor"),
                );
            }
        }
    }
    for (rect, span) in &w.boxes {
        if !inside(arena, *rect) {
            out.push(
                lint::OVERLAPPING_ROOMS
                    .at(*span, "box reaches outside the arena")
                    .with_label("outside the arena"),
            );
        }
    }
    for g in &w.gateways {
        let (a, b) = (&w.rooms[g.a], &w.rooms[g.b]);
        if g.width <= 0.0 {
            out.push(
                names::BAD_VALUE
                    .at(g.span, "gateway width must be positive")
                    .with_label(fmt_len(g.width)),
            );
            continue;
        }
        match shared_edge(a.rect, b.rect) {
            None => out.push(
                lint::GATEWAY_NOT_ADJACENT
                    .at(
                        g.span,
                        format!("rooms `{}` and `{}` share no wall", a.name, b.name),
                    )
                    .with_label("no wall to cut this gateway into")
                    .with_secondary(a.span, format!("`{}`", a.name))
                    .with_secondary(b.span, format!("`{}`", b.name)),
            ),
            Some(e) if e.to - e.from + EPS < g.width => out.push(
                lint::GATEWAY_NOT_ADJACENT
                    .at(
                        g.span,
                        format!(
                            "shared wall of `{}` and `{}` is shorter than the gateway",
                            a.name, b.name
                        ),
                    )
                    .with_label(format!(
                        "the wall is {}, the gateway {}",
                        fmt_len(e.to - e.from),
                        fmt_len(g.width)
                    )),
            ),
            Some(_) => {}
        }
    }
    if let Some(t) = &w.target {
        if let Where::At(p) = t.place {
            let disk = Rect {
                min: p - Vec2::splat(t.radius),
                max: p + Vec2::splat(t.radius),
            };
            if !inside(arena, disk) {
                out.push(
                    lint::OBJECT_OUTSIDE_ROOM
                        .at(t.span, "target is outside the arena")
                        .with_label("outside the arena"),
                );
            }
        }
        if t.radius <= 0.0 {
            out.push(
                names::BAD_VALUE
                    .at(t.span, "target radius must be positive")
                    .with_label(fmt_len(t.radius)),
            );
        }
    }
    if let StartIr::Rect(r, span) = w.start
        && !inside(arena, r)
    {
        out.push(
            lint::OBJECT_OUTSIDE_ROOM
                .at(span, "start region reaches outside the arena")
                .with_label("outside the arena"),
        );
    }
}

pub(super) fn round3(x: Real) -> Real {
    (x * 1000.0).round() / 1000.0
}

/// Square of floor one object needs in the area estimate (m²).
pub(super) fn footprint(radius: Real, clearance: Real) -> Real {
    let side = 2.0 * (radius + clearance);
    side * side
}

/// How many robots fit in a start region, estimated by area (each e-puck needs a square of
/// side 2 (radius + 1 cm)), and at least 1 when the simulator's sample region (the region
/// shrunk by the radius, its test) is not empty. The experiment compares its robot count
/// against this.
pub fn robot_capacity(region: Rect) -> u32 {
    let lo = region.min + Vec2::splat(ROBOT_RADIUS);
    let hi = region.max - Vec2::splat(ROBOT_RADIUS);
    if !(lo.x <= hi.x && lo.y <= hi.y) {
        return 0;
    }
    let area = (hi.x - lo.x) * (hi.y - lo.y);
    ((area / footprint(ROBOT_RADIUS, 0.01)).floor() as u32).max(1)
}

/// Placement lints of a layout in its world.
pub fn lint_layout(w: &WorldIr, l: &LayoutIr, out: &mut Vec<Diagnostic>) {
    let arena = Rect::from_corner_size(Vec2::ZERO, w.size);
    if l.radius <= 0.0 {
        out.push(
            names::BAD_VALUE
                .at(l.span, "object radius must be positive")
                .with_label(fmt_len(l.radius)),
        );
        return;
    }
    if l.clearance < 0.0 {
        out.push(
            names::BAD_VALUE
                .at(l.span, "object clearance must not be negative")
                .with_label(fmt_len(l.clearance)),
        );
    }
    let need = footprint(l.radius, l.clearance.max(0.0));
    for (ri, room) in w.rooms.iter().enumerate() {
        let in_room: Vec<&CountIr> = l.counts.iter().filter(|c| c.room == ri).collect();
        let random: Vec<&RandomIr> = l.random.iter().filter(|r| r.room == ri).collect();
        let n: u64 = in_room.iter().map(|c| c.count as u64).sum::<u64>()
            + random.iter().map(|r| r.count as u64).sum::<u64>();
        if n == 0 {
            continue;
        }
        let usable = shrink(room.rect, w.wall / 2.0 + l.clearance.max(0.0));
        let area = usable.size().x * usable.size().y;
        let fits = (area / need).floor() as u64;
        if n > fits {
            let last = in_room
                .last()
                .map(|c| c.span)
                .or(random.last().map(|r| r.span))
                .unwrap_or(l.span);
            out.push(
                lint::OVERCROWDED
                    .at(
                        last,
                        format!("{n} objects do not fit in room `{}`", room.name),
                    )
                    .with_label(format!("about {fits} fit by area"))
                    .with_help("use fewer or smaller objects, or a smaller clearance"),
            );
        }
    }
    for f in &l.fixed {
        let p = f.at;
        let disk = Rect {
            min: p - Vec2::splat(l.radius),
            max: p + Vec2::splat(l.radius),
        };
        if !inside(arena, disk) {
            out.push(
                lint::OBJECT_OUTSIDE_ROOM
                    .at(
                        f.span,
                        format!("object `{}` is outside the arena", f.object),
                    )
                    .with_label(arena_size(w)),
            );
        } else if !w.rooms.is_empty() && !w.rooms.iter().any(|r| inside(r.rect, disk)) {
            out.push(
                lint::OBJECT_OUTSIDE_ROOM
                    .with_severity(
                        Severity::Warning,
                        f.span,
                        format!("object `{}` is in no room", f.object),
                    )
                    .with_label("not inside any room")
                    .with_help("an object outside every room is evidence for none"),
            );
        }
    }
    for lm in &l.landmarks {
        if !inside(arena, lm.region) {
            out.push(
                lint::OBJECT_OUTSIDE_ROOM
                    .at(lm.span, "landmark region reaches outside the arena")
                    .with_label(format!(
                        "from ({}, {}) to ({}, {}); {}",
                        fmt_len(lm.region.min.x),
                        fmt_len(lm.region.min.y),
                        fmt_len(lm.region.max.x),
                        fmt_len(lm.region.max.y),
                        arena_size(w)
                    ))
                    .with_help(
                        "make the region smaller or move it; to centre a square of side `s` in an arena of side `a`, place it at ((a - s) / 2, (a - s) / 2)",
                    ),
            );
        } else {
            let usable = shrink(lm.region, l.clearance.max(0.0));
            let need = footprint(lm.radius, l.clearance.max(0.0));
            let fits = (usable.size().x * usable.size().y / need).floor() as u32;
            if lm.count > fits {
                out.push(
                    lint::OVERCROWDED
                        .at(
                            lm.span,
                            format!("{} landmarks do not fit in their region", lm.count),
                        )
                        .with_label(format!("about {fits} fit by area")),
                );
            }
        }
    }
}
