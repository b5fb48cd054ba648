//! Hand-built worlds and scenes for tests, benchmarks and examples.

use crate::math::{Real, Vec2};
use crate::rng::{self, Rng};
use crate::sim::engine::Sim;
use crate::sim::params::SimParams;
use crate::sim::world::{Pose, TargetDisk, World};
use crate::sim::world_spec::{
    BlobId, BlobSpec, CylinderSpec, Paint, PaintKind, PaintShape, Rect, RoomSpec, TargetPlace,
    WorldSpec,
};

pub use crate::sim::built_in::{GATEWAY_DEPTH, WALL, four_rooms_spec, office_grid};
use crate::sim::built_in::{blob_colour, rect, red_target};

/// A constructed scene: explicit walls, cylinders, paint, target and robot poses, nothing
/// random. Build with the chained methods, then [`Scene::world`] or [`Scene::sim`].
#[derive(Clone, Debug)]
pub struct Scene {
    spec: WorldSpec,
    target: Option<TargetDisk>,
    robots: Vec<Pose>,
}

impl Scene {
    /// An empty `w` x `h` m arena (closed by the simulator's boundary boxes), one room `A`.
    pub fn new(w: Real, h: Real) -> Scene {
        let all = rect(0.0, 0.0, w, h);
        Scene {
            spec: WorldSpec {
                name: "scene".into(),
                size: Vec2::new(w, h),
                walls: Vec::new(),
                rooms: vec![RoomSpec {
                    name: "A".into(),
                    rect: all,
                }],
                blobs: Vec::new(),
                paint: Vec::new(),
                cylinders: Vec::new(),
                placements: Vec::new(),
                target: None,
                start: all,
            },
            target: None,
            robots: Vec::new(),
        }
    }
    /// Replaces the rooms.
    pub fn rooms(mut self, rooms: &[(&str, Rect)]) -> Scene {
        self.spec.rooms = rooms
            .iter()
            .map(|(n, r)| RoomSpec {
                name: (*n).into(),
                rect: *r,
            })
            .collect();
        self
    }
    /// A solid box from `min` to `max`.
    pub fn wall(mut self, min: Vec2, max: Vec2) -> Scene {
        self.spec.walls.push(Rect { min, max });
        self
    }
    /// A cylinder with a new blob class; the class id is its index among cylinders.
    pub fn cylinder(mut self, center: Vec2, radius: Real) -> Scene {
        let id = BlobId(self.spec.blobs.len() as u16);
        self.spec.blobs.push(BlobSpec {
            name: format!("C{}", id.0),
            rgb: blob_colour(id.0 as usize),
            landmark: false,
        });
        self.spec.cylinders.push(CylinderSpec {
            center,
            radius,
            blob: id,
        });
        self
    }
    /// A painted rectangle.
    pub fn paint(mut self, r: Rect, grey: Real, kind: PaintKind) -> Scene {
        let g = (grey.clamp(0.0, 1.0) * 255.0) as u8;
        self.spec.paint.push(Paint {
            shape: PaintShape::Rect(r),
            grey,
            rgb: [g, g, g],
            kind,
        });
        self
    }
    /// The red target disk.
    pub fn target(mut self, center: Vec2, radius: Real) -> Scene {
        let mut t = red_target(TargetPlace::At(center));
        t.radius = radius;
        self.spec.target = Some(t);
        self.target = Some(TargetDisk { center, radius });
        self
    }
    /// A robot at (`x`, `y`) with heading `heading` (rad).
    pub fn robot(mut self, x: Real, y: Real, heading: Real) -> Scene {
        self.robots.push(Pose {
            pos: Vec2::new(x, y),
            heading,
        });
        self
    }
    /// The spec so far (without the robots).
    pub fn spec(&self) -> &WorldSpec {
        &self.spec
    }
    /// The world.
    pub fn world(&self) -> World {
        World::assemble(&self.spec, self.target, self.robots.clone())
    }
    /// A trial in this scene with `params`, noise stream from seed 0.
    pub fn sim(&self, params: SimParams) -> Sim {
        Sim::new(self.world(), params, rng::derive(0, &[rng::stream::NOISE]))
    }
}

/// A trial of `robots` robots in `spec` with seed `seed` (world and noise streams derived
/// from it), default parameters.
pub fn trial(
    spec: &WorldSpec,
    robots: usize,
    params: SimParams,
    seed: u64,
) -> Result<Sim, crate::sim::world::PlacementError> {
    let mut world_rng: Rng = rng::derive(seed, &[rng::stream::WORLD]);
    let world = World::build_with(spec, robots, &params, &mut world_rng)?;
    Ok(Sim::new(
        world,
        params,
        rng::derive(seed, &[rng::stream::NOISE]),
    ))
}
