//! Wall geometry: the arena's room outlines to wall segments with gateway openings cut out,
//! and the gateway paint.

use super::{
    EPS, GATEWAY_PAINT_MARGIN, Paint, PaintKind, PaintShape, Real, Rect, Vec2, WorldIr, grey,
    shared_edge,
};

/// Merges overlapping intervals (sorted by start).
pub(super) fn union(mut iv: Vec<(Real, Real)>) -> Vec<(Real, Real)> {
    iv.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out: Vec<(Real, Real)> = Vec::new();
    for (a, b) in iv {
        match out.last_mut() {
            Some(last) if a <= last.1 + EPS => last.1 = last.1.max(b),
            _ => out.push((a, b)),
        }
    }
    out
}

/// Removes `(a, b)` from every interval.
pub(super) fn cut(iv: Vec<(Real, Real)>, a: Real, b: Real) -> Vec<(Real, Real)> {
    let mut out = Vec::new();
    for (x, y) in iv {
        if b <= x || a >= y {
            out.push((x, y));
            continue;
        }
        if a > x + EPS {
            out.push((x, a));
        }
        if b < y - EPS {
            out.push((b, y));
        }
    }
    out
}

/// One line of walls: all room edges on `x = at` (vertical) or `y = at`.
pub(super) struct Line {
    vertical: bool,
    at: Real,
    spans: Vec<(Real, Real)>,
}

pub(super) fn line_index(lines: &mut Vec<Line>, vertical: bool, at: Real) -> usize {
    if let Some(i) = lines
        .iter()
        .position(|l| l.vertical == vertical && (l.at - at).abs() < EPS)
    {
        return i;
    }
    lines.push(Line {
        vertical,
        at,
        spans: Vec::new(),
    });
    lines.len() - 1
}

/// Walls and gateway paint derived from the rooms (the arena boundary not included).
pub(super) fn room_walls(w: &WorldIr) -> (Vec<Rect>, Vec<Paint>) {
    let t = w.wall;
    let half = t / 2.0;
    let mut lines: Vec<Line> = Vec::new();
    for room in &w.rooms {
        let r = room.rect;
        let edges = [
            (true, r.min.x, r.min.y, r.max.y, w.size.x),
            (true, r.max.x, r.min.y, r.max.y, w.size.x),
            (false, r.min.y, r.min.x, r.max.x, w.size.y),
            (false, r.max.y, r.min.x, r.max.x, w.size.y),
        ];
        for (vertical, at, from, to, limit) in edges {
            // Edges on the arena boundary are covered by the boundary walls.
            if at.abs() < EPS || (at - limit).abs() < EPS {
                continue;
            }
            let along = if vertical { w.size.y } else { w.size.x };
            let i = line_index(&mut lines, vertical, at);
            lines[i]
                .spans
                .push(((from - half).max(0.0), (to + half).min(along)));
        }
    }
    for l in &mut lines {
        l.spans = union(std::mem::take(&mut l.spans));
    }
    let mut paint = Vec::new();
    for g in &w.gateways {
        let Some(e) = shared_edge(w.rooms[g.a].rect, w.rooms[g.b].rect) else {
            continue;
        };
        let centre = (e.from + e.to) / 2.0;
        let (a, b) = (centre - g.width / 2.0, centre + g.width / 2.0);
        if let Some(l) = lines
            .iter_mut()
            .find(|l| l.vertical == e.vertical && (l.at - e.at).abs() < EPS)
        {
            l.spans = cut(std::mem::take(&mut l.spans), a, b);
        }
        let across = (
            e.at - half - GATEWAY_PAINT_MARGIN,
            e.at + half + GATEWAY_PAINT_MARGIN,
        );
        let rect = if e.vertical {
            Rect {
                min: Vec2::new(across.0, a),
                max: Vec2::new(across.1, b),
            }
        } else {
            Rect {
                min: Vec2::new(a, across.0),
                max: Vec2::new(b, across.1),
            }
        };
        paint.push(Paint {
            shape: PaintShape::Rect(rect),
            grey: grey(g.rgb),
            rgb: g.rgb,
            kind: PaintKind::Gateway,
        });
    }
    let mut walls = Vec::new();
    for l in &lines {
        for &(a, b) in &l.spans {
            walls.push(if l.vertical {
                Rect {
                    min: Vec2::new(l.at - half, a),
                    max: Vec2::new(l.at + half, b),
                }
            } else {
                Rect {
                    min: Vec2::new(a, l.at - half),
                    max: Vec2::new(b, l.at + half),
                }
            });
        }
    }
    (walls, paint)
}
