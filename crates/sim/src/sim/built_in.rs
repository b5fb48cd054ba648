//! The built-in worlds as specs: the study's four rooms and the office grid of the benchmarks.
//! Data only (below the engine), so that any file's tests can build them; [`crate::sim::testing`]
//! re-exports them beside its scenes.

use crate::math::{Real, Vec2};
use crate::sim::world_spec::{
    BlobId, BlobSpec, Paint, PaintKind, PaintShape, Placement, Rect, RoomSpec, TargetPlace,
    TargetSpec, WorldSpec,
};

/// Wall thickness of the built-in worlds, m.
pub const WALL: Real = 0.05;
/// Depth of gateway paint across a wall (wall thickness plus 0.1 m on each side), m.
pub const GATEWAY_DEPTH: Real = WALL + 0.2;

pub(crate) fn rect(x0: Real, y0: Real, x1: Real, y1: Real) -> Rect {
    Rect {
        min: Vec2::new(x0, y0),
        max: Vec2::new(x1, y1),
    }
}

fn black(r: Rect) -> Paint {
    Paint {
        shape: PaintShape::Rect(r),
        grey: 0.0,
        rgb: [0, 0, 0],
        kind: PaintKind::Gateway,
    }
}

pub(crate) fn red_target(place: TargetPlace) -> TargetSpec {
    TargetSpec {
        place,
        radius: 0.1,
        grey: 0.299,
        rgb: [255, 0, 0],
    }
}

/// Blob colours for generated object classes.
pub(crate) fn blob_colour(i: usize) -> [u8; 3] {
    const C: [[u8; 3]; 8] = [
        [0, 0, 255],
        [0, 200, 0],
        [255, 200, 0],
        [200, 0, 200],
        [0, 200, 200],
        [255, 120, 0],
        [120, 60, 0],
        [120, 120, 255],
    ];
    C[i % C.len()]
}

/// One object class `O<i+1>` per region `i`, and `count` objects of it (radius 0.1 m,
/// clearance 0.05 m) placed in that region.
fn class_per_room(
    regions: impl IntoIterator<Item = Rect>,
    count: u32,
) -> (Vec<BlobSpec>, Vec<Placement>) {
    regions
        .into_iter()
        .enumerate()
        .map(|(i, region)| {
            let blob = BlobSpec {
                name: format!("O{}", i + 1),
                rgb: blob_colour(i),
                landmark: false,
            };
            let placement = Placement {
                blob: BlobId(i as u16),
                count,
                region,
                radius: 0.1,
                clearance: 0.05,
            };
            (blob, placement)
        })
        .unzip()
}

/// The study's arena: 10 x 10 m, four 5 x 5 m rooms R1 (top-left), R2 (top-right), R3
/// (bottom-right), R4 (bottom-left); 0.05 m walls along x = 5 and y = 5 with 1 m gateways
/// (R1-R2 at y 7-8, R4-R3 at y 2-3, R1-R4 at x 2-3, R2-R3 at x 7-8) painted black;
/// 4 objects of class O`i` (radius 0.1 m, clearance 0.05 m) in room R`i`; a red target disk
/// (radius 0.1 m) at random in R3; robots start in R1. The boundary is added by the simulator.
pub fn four_rooms_spec() -> WorldSpec {
    let h = WALL / 2.0;
    let (lo, hi) = (5.0 - h, 5.0 + h);
    let walls = vec![
        // Vertical wall x = 5: gaps y 2-3 (R4-R3) and 7-8 (R1-R2).
        rect(lo, 0.0, hi, 2.0),
        rect(lo, 3.0, hi, 7.0),
        rect(lo, 8.0, hi, 10.0),
        // Horizontal wall y = 5: gaps x 2-3 (R1-R4) and 7-8 (R2-R3).
        rect(0.0, lo, 2.0, hi),
        rect(3.0, lo, 7.0, hi),
        rect(8.0, lo, 10.0, hi),
    ];
    let d = GATEWAY_DEPTH / 2.0;
    let paint = vec![
        black(rect(5.0 - d, 7.0, 5.0 + d, 8.0)),
        black(rect(5.0 - d, 2.0, 5.0 + d, 3.0)),
        black(rect(2.0, 5.0 - d, 3.0, 5.0 + d)),
        black(rect(7.0, 5.0 - d, 8.0, 5.0 + d)),
    ];
    let rooms = [
        ("R1", rect(0.0, 5.0, 5.0, 10.0)),
        ("R2", rect(5.0, 5.0, 10.0, 10.0)),
        ("R3", rect(5.0, 0.0, 10.0, 5.0)),
        ("R4", rect(0.0, 0.0, 5.0, 5.0)),
    ];
    let (blobs, placements) = class_per_room(rooms.map(|(_, r)| r), 4);
    WorldSpec {
        name: "four_rooms".into(),
        size: Vec2::new(10.0, 10.0),
        walls,
        rooms: rooms
            .iter()
            .map(|(n, r)| RoomSpec {
                name: (*n).into(),
                rect: *r,
            })
            .collect(),
        blobs,
        paint,
        cylinders: Vec::new(),
        placements,
        target: Some(red_target(TargetPlace::Within(rooms[2].1))),
        start: rooms[0].1,
    }
}

/// A `cols` x `rows` grid of square rooms of `room` m (named `R<row>_<col>`, row 0 at the
/// bottom), with a 1 m black gateway in the middle of every shared wall, `objects` cylinders
/// per room (one class per room), the target at random in the top-right room and robots
/// starting anywhere in the arena. `office_grid(4, 4, 8.0, 4)` is the 32 x 32 m benchmark world.
pub fn office_grid(cols: u32, rows: u32, room: Real, objects: u32) -> WorldSpec {
    let h = WALL / 2.0;
    let d = GATEWAY_DEPTH / 2.0;
    let (w, ht) = (cols as Real * room, rows as Real * room);
    let mut walls = Vec::new();
    let mut paint = Vec::new();
    for c in 1..cols {
        let x = c as Real * room;
        for r in 0..rows {
            let (y0, y1) = (r as Real * room, (r + 1) as Real * room);
            let (g0, g1) = ((y0 + y1) / 2.0 - 0.5, (y0 + y1) / 2.0 + 0.5);
            walls.push(rect(x - h, y0, x + h, g0));
            walls.push(rect(x - h, g1, x + h, y1));
            paint.push(black(rect(x - d, g0, x + d, g1)));
        }
    }
    for r in 1..rows {
        let y = r as Real * room;
        for c in 0..cols {
            let (x0, x1) = (c as Real * room, (c + 1) as Real * room);
            let (g0, g1) = ((x0 + x1) / 2.0 - 0.5, (x0 + x1) / 2.0 + 0.5);
            walls.push(rect(x0, y - h, g0, y + h));
            walls.push(rect(g1, y - h, x1, y + h));
            paint.push(black(rect(g0, y - d, g1, y + d)));
        }
    }
    let mut rooms = Vec::new();
    for r in 0..rows {
        for c in 0..cols {
            let x0 = c as Real * room;
            let y0 = r as Real * room;
            rooms.push(RoomSpec {
                name: format!("R{r}_{c}"),
                rect: rect(x0, y0, x0 + room, y0 + room),
            });
        }
    }
    let target_room = rooms[rooms.len() - 1].rect;
    let (blobs, placements) = class_per_room(rooms.iter().map(|r| r.rect), objects);
    WorldSpec {
        name: format!("office_{cols}x{rows}"),
        size: Vec2::new(w, ht),
        walls,
        blobs,
        paint,
        cylinders: Vec::new(),
        placements,
        rooms,
        target: Some(red_target(TargetPlace::Within(target_room))),
        start: rect(0.0, 0.0, w, ht),
    }
}
