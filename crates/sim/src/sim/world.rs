//! A trial's live world: static geometry from a [`WorldSpec`] plus its random placements.

use parry2d::bounding_volume::Aabb;
use parry2d::query::PointQuery;
use rand::RngExt;

use crate::math::{Real, Vec2};
use crate::rng::Rng;
use crate::sim::grid::{CELL, CellLists, CellTriples, GridDims};
use crate::sim::params::{GROUND_REACH, SimParams};
use crate::sim::world_spec::{
    BlobId, BlobSpec, Paint, PaintKind, PaintShape, Rect, RoomId, RoomSpec, TargetPlace, WorldSpec,
};

/// Attempts per placed item before [`World::build`] gives up.
pub const PLACEMENT_ATTEMPTS: u32 = 10_000;
/// Free space kept between the target disk's edge and any wall, m.
pub const TARGET_WALL_CLEARANCE: Real = 0.1;
/// Free space kept between a starting robot and walls, cylinders, the target and other
/// robots, m.
pub const ROBOT_CLEARANCE: Real = 0.01;
/// Thickness of the boundary boxes the simulator adds just outside the arena, m.
pub const BOUNDARY_THICKNESS: Real = 0.1;

/// A robot pose in world coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    pub pos: Vec2,
    /// Heading, rad, counter-clockwise from +x.
    pub heading: Real,
}

/// A solid cylinder carrying a blob.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder {
    pub center: Vec2,
    pub radius: Real,
    pub blob: BlobId,
}

/// The target disk as placed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TargetDisk {
    pub center: Vec2,
    pub radius: Real,
}

/// What did not fit when building a world.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlacementError {
    #[error(
        "could not place the target inside its region after {attempts} attempts (radius {radius} m, {clearance} m from walls)"
    )]
    Target {
        attempts: u32,
        radius: Real,
        clearance: Real,
    },
    #[error(
        "could not place object `{blob}`: placed {placed} of {requested} after {attempts} attempts for the next one"
    )]
    Objects {
        blob: String,
        placed: u32,
        requested: u32,
        attempts: u32,
    },
    #[error(
        "could not place robots in the start region: placed {placed} of {requested} after {attempts} attempts for the next one"
    )]
    Robots {
        placed: usize,
        requested: usize,
        attempts: u32,
    },
}

/// Static geometry binned in a uniform grid (built once per world).
#[derive(Clone, Debug)]
pub struct StaticIndex {
    pub dims: GridDims,
    /// Walls within `margin` of each cell.
    pub walls: CellLists,
    /// Cylinders whose disk comes within `margin` of each cell.
    pub cylinders: CellLists,
    /// Paint patches overlapping each cell (no margin).
    pub paint: CellLists,
    /// `walls`, `cylinders` and `paint` merged, for the sense pass's one lookup per robot.
    pub cells: CellTriples,
    /// The margin walls and cylinders were binned with, m.
    pub margin: Real,
}

/// A trial's world: everything static, plus where the robots start.
#[derive(Clone, Debug)]
pub struct World {
    pub name: String,
    pub size: Vec2,
    /// Solid boxes: the spec's walls followed by four boundary boxes outside the arena.
    pub walls: Vec<Aabb>,
    /// Fixed cylinders followed by placed ones, in placement order.
    pub cylinders: Vec<Cylinder>,
    /// Floor paint, bottom first; the target disk (if any) is the last patch.
    pub paint: Vec<Paint>,
    pub target: Option<TargetDisk>,
    pub rooms: Vec<RoomSpec>,
    pub blobs: Vec<BlobSpec>,
    /// Initial robot poses, one per robot.
    pub starts: Vec<Pose>,
    pub index: StaticIndex,
}

fn rect_aabb(r: &Rect) -> Aabb {
    Aabb::new(r.min, r.max)
}

fn paint_bounds(p: &Paint) -> Rect {
    match p.shape {
        PaintShape::Disk { center, radius } => Rect {
            min: center - Vec2::splat(radius),
            max: center + Vec2::splat(radius),
        },
        PaintShape::Rect(r) => r,
    }
}

fn paint_contains(p: &Paint, q: Vec2) -> bool {
    match p.shape {
        PaintShape::Disk { center, radius } => (q - center).length_squared() <= radius * radius,
        PaintShape::Rect(r) => r.contains(q),
    }
}

/// Distance from `p` to a paint patch (0 inside).
fn paint_distance(p: &Paint, q: Vec2) -> Real {
    match p.shape {
        PaintShape::Disk { center, radius } => ((q - center).length() - radius).max(0.0),
        PaintShape::Rect(r) => rect_aabb(&r).distance_to_local_point(q, true),
    }
}

fn uniform_in(rng: &mut Rng, min: Vec2, max: Vec2) -> Vec2 {
    Vec2::new(
        min.x + (max.x - min.x) * rng.random::<Real>(),
        min.y + (max.y - min.y) * rng.random::<Real>(),
    )
}

impl World {
    /// Builds a trial's world with the default e-puck body, see [`World::build_with`].
    pub fn build(spec: &WorldSpec, robots: usize, rng: &mut Rng) -> Result<World, PlacementError> {
        World::build_with(spec, robots, &SimParams::default(), rng)
    }

    /// Builds a trial's world: static geometry from `spec`, then, drawing from `rng` (the
    /// trial's world stream) in this order, the target, each placement in spec order, and
    /// `robots` start poses.
    ///
    /// Rules (a candidate is drawn uniformly and rejected until it fits, at most
    /// [`PLACEMENT_ATTEMPTS`] times per item):
    /// - target (`Within`): centre inside the region shrunk by the radius; the disk at least
    ///   [`TARGET_WALL_CLEARANCE`] from walls, not overlapping gateway paint or cylinders.
    /// - objects: centre inside the region shrunk by the radius; at least `clearance` from
    ///   walls and gateway paint, and `clearance` between its edge and the target disk and
    ///   every other cylinder.
    /// - robots: centre inside the start region shrunk by the body radius, heading uniform
    ///   in [-pi, pi); at least [`ROBOT_CLEARANCE`] from walls, cylinders, the target disk
    ///   and other robots.
    pub fn build_with(
        spec: &WorldSpec,
        robots: usize,
        params: &SimParams,
        rng: &mut Rng,
    ) -> Result<World, PlacementError> {
        let mut world = World::static_part(spec);
        world.place_target(spec, rng)?;
        for pl in &spec.placements {
            let mut placed = 0;
            'item: while placed < pl.count {
                let lo = pl.region.min + Vec2::splat(pl.radius);
                let hi = pl.region.max - Vec2::splat(pl.radius);
                if lo.x <= hi.x && lo.y <= hi.y {
                    for _ in 0..PLACEMENT_ATTEMPTS {
                        let c = uniform_in(rng, lo, hi);
                        if world.cylinder_fits(c, pl.radius, pl.clearance) {
                            world.cylinders.push(Cylinder {
                                center: c,
                                radius: pl.radius,
                                blob: pl.blob,
                            });
                            placed += 1;
                            continue 'item;
                        }
                    }
                }
                let blob = spec
                    .blobs
                    .get(pl.blob.0 as usize)
                    .map_or_else(|| format!("#{}", pl.blob.0), |b| b.name.clone());
                return Err(PlacementError::Objects {
                    blob,
                    placed,
                    requested: pl.count,
                    attempts: PLACEMENT_ATTEMPTS,
                });
            }
        }
        let r = params.robot_radius;
        let lo = spec.start.min + Vec2::splat(r);
        let hi = spec.start.max - Vec2::splat(r);
        'robot: while world.starts.len() < robots {
            if lo.x <= hi.x && lo.y <= hi.y {
                for _ in 0..PLACEMENT_ATTEMPTS {
                    let c = uniform_in(rng, lo, hi);
                    let heading = (rng.random::<Real>() * 2.0 - 1.0) * std::f32::consts::PI;
                    if world.robot_fits(c, r) {
                        world.starts.push(Pose { pos: c, heading });
                        continue 'robot;
                    }
                }
            }
            return Err(PlacementError::Robots {
                placed: world.starts.len(),
                requested: robots,
                attempts: PLACEMENT_ATTEMPTS,
            });
        }
        world.reindex_for(params);
        Ok(world)
    }

    /// The spec's static part (walls, fixed cylinders, paint, rooms), no target, no robots.
    fn static_part(spec: &WorldSpec) -> World {
        let mut walls: Vec<Aabb> = spec.walls.iter().map(rect_aabb).collect();
        // NOTE: the arena is always closed by four boxes just outside [0, size], whatever
        // the spec's walls say, so a spec without boundary walls cannot lose robots.
        let (w, h, t) = (spec.size.x, spec.size.y, BOUNDARY_THICKNESS);
        walls.push(Aabb::new(Vec2::new(-t, -t), Vec2::new(w + t, 0.0)));
        walls.push(Aabb::new(Vec2::new(-t, h), Vec2::new(w + t, h + t)));
        walls.push(Aabb::new(Vec2::new(-t, 0.0), Vec2::new(0.0, h)));
        walls.push(Aabb::new(Vec2::new(w, 0.0), Vec2::new(w + t, h)));
        let cylinders = spec
            .cylinders
            .iter()
            .map(|c| Cylinder {
                center: c.center,
                radius: c.radius,
                blob: c.blob,
            })
            .collect();
        let dims = GridDims::new(Vec2::ZERO, spec.size, CELL);
        World {
            name: spec.name.clone(),
            size: spec.size,
            walls,
            cylinders,
            paint: spec.paint.clone(),
            target: None,
            rooms: spec.rooms.clone(),
            blobs: spec.blobs.clone(),
            starts: Vec::new(),
            index: StaticIndex {
                dims,
                walls: CellLists::default(),
                cylinders: CellLists::default(),
                paint: CellLists::default(),
                cells: CellTriples::default(),
                margin: 0.0,
            },
        }
    }

    fn place_target(&mut self, spec: &WorldSpec, rng: &mut Rng) -> Result<(), PlacementError> {
        let Some(t) = &spec.target else {
            return Ok(());
        };
        let center = match t.place {
            TargetPlace::At(c) => c,
            TargetPlace::Within(region) => {
                let lo = region.min + Vec2::splat(t.radius);
                let hi = region.max - Vec2::splat(t.radius);
                let mut found = None;
                if lo.x <= hi.x && lo.y <= hi.y {
                    for _ in 0..PLACEMENT_ATTEMPTS {
                        let c = uniform_in(rng, lo, hi);
                        if self.target_fits(c, t.radius) {
                            found = Some(c);
                            break;
                        }
                    }
                }
                found.ok_or(PlacementError::Target {
                    attempts: PLACEMENT_ATTEMPTS,
                    radius: t.radius,
                    clearance: TARGET_WALL_CLEARANCE,
                })?
            }
        };
        self.target = Some(TargetDisk {
            center,
            radius: t.radius,
        });
        self.paint.push(Paint {
            shape: PaintShape::Disk {
                center,
                radius: t.radius,
            },
            grey: t.grey,
            rgb: t.rgb,
            kind: PaintKind::Target,
        });
        Ok(())
    }

    fn wall_distance(&self, p: Vec2) -> Real {
        self.walls
            .iter()
            .map(|w| w.distance_to_local_point(p, true))
            .fold(Real::INFINITY, Real::min)
    }

    fn target_fits(&self, c: Vec2, radius: Real) -> bool {
        self.wall_distance(c) >= radius + TARGET_WALL_CLEARANCE
            && self
                .paint
                .iter()
                .filter(|p| p.kind == PaintKind::Gateway)
                .all(|p| paint_distance(p, c) > radius)
            && self
                .cylinders
                .iter()
                .all(|o| (o.center - c).length() > o.radius + radius)
    }

    /// Whether `c` is at least `gap` from every wall and from the edges of the target and of
    /// every cylinder placed so far.
    fn clear_of_solids(&self, c: Vec2, gap: Real) -> bool {
        self.wall_distance(c) >= gap
            && self
                .target
                .is_none_or(|t| (t.center - c).length() >= t.radius + gap)
            && self
                .cylinders
                .iter()
                .all(|o| (o.center - c).length() >= o.radius + gap)
    }

    fn cylinder_fits(&self, c: Vec2, radius: Real, clearance: Real) -> bool {
        let gap = radius + clearance;
        self.clear_of_solids(c, gap)
            && self
                .paint
                .iter()
                .filter(|p| p.kind == PaintKind::Gateway)
                .all(|p| paint_distance(p, c) >= gap)
    }

    fn robot_fits(&self, c: Vec2, r: Real) -> bool {
        let gap = r + ROBOT_CLEARANCE;
        self.clear_of_solids(c, gap) && self.starts.iter().all(|s| (s.pos - c).length() >= r + gap)
    }

    /// Bins walls, cylinders and paint into the static grid. Margin: the largest distance a
    /// robot centre must see walls and cylinders at (camera, radio, IR reach, contacts).
    fn reindex(&mut self) {
        self.reindex_for(&SimParams::default());
    }

    /// Re-bins static geometry so that queries reach as far as `params` need.
    pub(crate) fn reindex_for(&mut self, params: &SimParams) {
        let margin = params
            .camera_range
            .max(params.rab_range)
            .max(params.robot_radius + params.proximity_range)
            .max(2.0 * params.robot_radius)
            + 0.05;
        let dims = self.index.dims;
        let wall_rects: Vec<Rect> = self
            .walls
            .iter()
            .map(|a| Rect {
                min: a.mins,
                max: a.maxs,
            })
            .collect();
        let cyl_rects: Vec<Rect> = self
            .cylinders
            .iter()
            .map(|c| Rect {
                min: c.center - Vec2::splat(c.radius),
                max: c.center + Vec2::splat(c.radius),
            })
            .collect();
        let paint_rects: Vec<Rect> = self.paint.iter().map(paint_bounds).collect();
        // A cell's walls must cover every point within `margin` of any point of the cell.
        let walls = CellLists::build(&dims, &wall_rects, margin);
        let cylinders = CellLists::build(&dims, &cyl_rects, margin);
        let paint = CellLists::build(&dims, &paint_rects, GROUND_REACH);
        self.index = StaticIndex {
            dims,
            cells: CellTriples::merge(&walls, &cylinders, &paint),
            walls,
            cylinders,
            paint,
            margin,
        };
    }

    /// The room containing `p` (the first in spec order when rooms share a border).
    pub fn room_at(&self, p: Vec2) -> Option<RoomId> {
        self.rooms
            .iter()
            .position(|r| r.rect.contains(p))
            .map(|i| RoomId(i as u16))
    }

    /// The top-most paint patch under `p`, by index into `paint`.
    #[inline]
    pub fn paint_at(&self, p: Vec2) -> Option<usize> {
        self.paint_among(self.index.paint.get(self.index.dims.index(p)), p)
    }

    /// The top-most patch under `p` among `cell` (a cell's paint list, ascending): the
    /// list of the cell of any point within [`GROUND_REACH`] of `p` will do.
    #[inline]
    pub fn paint_among(&self, cell: &[u32], p: Vec2) -> Option<usize> {
        cell.iter()
            .rev()
            .map(|&i| i as usize)
            .find(|&i| paint_contains(&self.paint[i], p))
    }

    /// Floor grey level under `p` (white 1.0 where unpainted).
    pub fn grey_at(&self, p: Vec2) -> Real {
        self.paint_at(p).map_or(1.0, |i| self.paint[i].grey)
    }

    /// Number of robots the world was built for.
    pub fn robots(&self) -> usize {
        self.starts.len()
    }

    /// Assembles a world from explicit parts (used by [`crate::sim::testing::Scene`]).
    pub(crate) fn assemble(
        spec: &WorldSpec,
        target: Option<TargetDisk>,
        starts: Vec<Pose>,
    ) -> World {
        let mut w = World::static_part(spec);
        if let (Some(t), Some(ts)) = (target, &spec.target) {
            w.target = Some(t);
            w.paint.push(Paint {
                shape: PaintShape::Disk {
                    center: t.center,
                    radius: t.radius,
                },
                grey: ts.grey,
                rgb: ts.rgb,
                kind: PaintKind::Target,
            });
        }
        w.starts = starts;
        w.reindex();
        w
    }

    /// Heap bytes held by the world.
    pub fn heap_bytes(&self) -> usize {
        self.walls.capacity() * size_of::<Aabb>()
            + self.cylinders.capacity() * size_of::<Cylinder>()
            + self.paint.capacity() * size_of::<Paint>()
            + self.starts.capacity() * size_of::<Pose>()
            + self.index.walls.heap_bytes()
            + self.index.cylinders.heap_bytes()
            + self.index.paint.heap_bytes()
            + self.index.cells.heap_bytes()
    }
}
