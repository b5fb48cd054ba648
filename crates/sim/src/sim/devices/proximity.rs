//! `proximity(i)`: the e-puck's eight IR proximity sensors ps0..ps7, 0 far to 1 touching.
//!
//! Each sensor is a ray from the robot's centre along its angle
//! ([`PROXIMITY_ANGLES_DEG`](crate::sim::params::PROXIMITY_ANGLES_DEG)); the reading is the study's IR response
//! ([`proximity_response`]) of the free distance to the nearest wall, cylinder or robot
//! along it, plus uniform noise ([`SimParams::proximity_noise`](crate::sim::SimParams)).

use parry2d::bounding_volume::Aabb;

use super::{Class, DeviceRow, Here, Index, Reading, Sense, Sensed, Unit, clamp, per_robot};
use crate::math::{Real, Vec2};
use crate::rng::Rng;
use crate::sim::grid::CellPairs;
use crate::sim::params::{SimParams, proximity_response};
use crate::sim::world::World;

/// Number of IR proximity sensors (ps0..ps7).
pub const PROXIMITY_COUNT: usize = 8;

pub const ROW: DeviceRow = DeviceRow {
    name: "proximity",
    class: Class::Sensor,
    index: Index::Count(PROXIMITY_COUNT as u8),
    range: (0.0, 1.0),
    unit: Unit::None,
    doc: "IR proximity sensor ps0..ps7, 0 far to 1 touching, clamped to the concept's range",
};

/// Upper bound on obstacles of one kind considered by one robot's proximity rays; more
/// than this many within 8.5 cm cannot occur with non-overlapping bodies of the e-puck's size.
const NEAR_CAP: usize = 24;

pub struct Proximity;

/// A cylinder as the IR rays see it: centre and radius, m.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReachCylinder {
    pub center: Vec2,
    pub radius: Real,
}

/// Per cell of the world's static grid, the walls and cylinders an IR ray of a robot in the
/// cell may reach ([`reach_lists`]).
pub type Reach = CellPairs<Aabb, ReachCylinder>;

/// Margin of [`reach_lists`] beyond the IR reach, m: covers the rounding of the cell a
/// position falls in and of the pass's `f32` distances, many times over.
const REACH_SLACK: f64 = 1e-3;

/// [`Reach`] of `world` for a robot of `params`: of each cell's walls and cylinders (the
/// static grid's lists, in their order), those within IR reach (`robot_radius +
/// proximity_range` from the centre, and [`REACH_SLACK`]) of some point of the cell. The
/// grid's border cells reach out to infinity (a position outside the grid falls in them).
///
/// NOTE: the proximity pass culls a robot's walls and cylinders by distance; every one that
/// passes that test for a robot in the cell is in these lists, and nothing else is, so the
/// pass finds the same obstacles in the same order as over the cell's whole lists (which
/// reach as far as the camera and the radio), with fewer to test: most cells have none.
pub fn reach_lists(world: &World, params: &SimParams) -> Reach {
    let index = &world.index;
    let dims = index.dims;
    let reach = f64::from(params.robot_radius + params.proximity_range) + REACH_SLACK;
    let (ox, oy, size) = (
        f64::from(dims.origin.x),
        f64::from(dims.origin.y),
        f64::from(dims.cell),
    );
    let (nx, ny) = (dims.nx as usize, dims.ny as usize);
    // The cell's extent, border cells unbounded outwards.
    let span = |k: usize, n: usize, o: f64| {
        let lo = if k == 0 {
            f64::NEG_INFINITY
        } else {
            o + k as f64 * size
        };
        let hi = if k + 1 >= n {
            f64::INFINITY
        } else {
            o + (k + 1) as f64 * size
        };
        (lo, hi)
    };
    // Distance along one axis from `[a, b]` to `[lo, hi]` (0 when they overlap).
    let gap = |a: f64, b: f64, (lo, hi): (f64, f64)| (a - hi).max(lo - b).max(0.0);
    Reach::build(dims.len(), |c, walls, cylinders| {
        let (sx, sy) = (span(c % nx, nx, ox), span(c / nx.max(1), ny, oy));
        for &w in index.walls.get(c) {
            let b = &world.walls[w as usize];
            let dx = gap(f64::from(b.mins.x), f64::from(b.maxs.x), sx);
            let dy = gap(f64::from(b.mins.y), f64::from(b.maxs.y), sy);
            if dx * dx + dy * dy <= reach * reach {
                walls.push(*b);
            }
        }
        for &k in index.cylinders.get(c) {
            let cy = &world.cylinders[k as usize];
            let (x, y) = (f64::from(cy.center.x), f64::from(cy.center.y));
            let (dx, dy) = (gap(x, x, sx), gap(y, y, sy));
            let lim = reach + f64::from(cy.radius);
            if dx * dx + dy * dy <= lim * lim {
                cylinders.push(ReachCylinder {
                    center: cy.center,
                    radius: cy.radius,
                });
            }
        }
    })
}

/// The obstacles one robot's rays are cast against: other robots, walls (with the ray
/// origin's differences), cylinders.
pub struct Candidates {
    robots: [u32; NEAR_CAP],
    walls: [NearBox; NEAR_CAP],
    cylinders: [ReachCylinder; NEAR_CAP],
}

impl Default for Candidates {
    fn default() -> Candidates {
        Candidates {
            robots: [0; NEAR_CAP],
            walls: [NearBox::EMPTY; NEAR_CAP],
            cylinders: [ReachCylinder::default(); NEAR_CAP],
        }
    }
}

impl Sense for Proximity {
    /// `proximity[r * PROXIMITY_COUNT + i]`: reading of sensor ps`i` in [0, 1].
    type Column = Vec<Real>;
    type Rows<'a> = &'a mut [[Real; PROXIMITY_COUNT]];
    type Scratch = Candidates;

    fn column(robots: usize) -> Vec<Real> {
        vec![0.0; robots * PROXIMITY_COUNT]
    }

    #[inline(always)]
    fn rows(column: &mut Vec<Real>, robots: usize) -> &mut [[Real; PROXIMITY_COUNT]] {
        per_robot(column, robots)
    }

    /// Culls obstacles by distance, then casts the 8 rays from the centre.
    #[inline(always)]
    fn sense(
        here: &Here,
        out: &mut Sensed,
        noise: &mut Rng,
        scratch: &mut Candidates,
        rows: &mut &mut [[Real; PROXIMITY_COUNT]],
    ) {
        let (p, params) = (here.pos, here.params);
        let radius = params.robot_radius;
        let reach = radius + params.proximity_range;
        let reach2 = reach * reach;
        // NOTE: the candidate lists live across robots (only `[..n_*]` is read), so they are
        // not zeroed once per robot.
        let Candidates {
            robots: near_r,
            walls: near_w,
            cylinders: near_c,
        } = scratch;
        let robot_reach = reach + radius;
        let mut n_near_r = 0;
        for nb in here.close {
            if nb.d2 < robot_reach * robot_reach && n_near_r < NEAR_CAP {
                near_r[n_near_r] = nb.j as u32;
                n_near_r += 1;
            }
        }
        let mut n_near_w = 0;
        // NOTE: squared distances, no square root. A wall within rounding of the edge of
        // reach may be kept or culled; both are right (a ray could only touch it at the
        // end of its reach, where the study's curve reads 0 anyway).
        // (The cell's walls and cylinders within IR reach of it, `reach_lists`: the culls
        // of the cell's whole lists, most of which never pass.)
        for b in here.reach_walls {
            if n_near_w < NEAR_CAP && (p - p.clamp(b.mins, b.maxs)).length_squared() <= reach2 {
                near_w[n_near_w] = NearBox::new(b.mins, b.maxs, p);
                n_near_w += 1;
            }
        }
        let mut n_near_c = 0;
        for cy in here.reach_cylinders {
            let lim = reach + cy.radius;
            if n_near_c < NEAR_CAP && (cy.center - p).length_squared() <= lim * lim {
                near_c[n_near_c] = *cy;
                n_near_c += 1;
            }
        }
        out.clear = n_near_w + n_near_c == 0;
        // (An array, so that the passes over the 8 readings compile to vector code.)
        let prox = &mut rows[here.r];
        if n_near_w + n_near_c + n_near_r == 0 {
            prox.fill(0.0);
        } else {
            let dirs: [Vec2; PROXIMITY_COUNT] =
                std::array::from_fn(|i| here.world_of(sensor_dir(i)));
            let mut tois = [reach; PROXIMITY_COUNT];
            let walls = &near_w[..n_near_w];
            if let Some(fan) = RayFan::new(&dirs) {
                for w in walls {
                    w.cast_fan(&fan, &mut tois);
                }
            } else {
                // A direction with a zero component (the heading a multiple of a right
                // angle from a sensor's): ray by ray, with parry's zero-component rule.
                for (d, toi) in dirs.iter().zip(tois.iter_mut()) {
                    let dir = RayDir::new(*d);
                    for w in walls {
                        if let Some(t) = w.cast(&dir, *toi) {
                            *toi = t;
                        }
                    }
                }
            }
            // Cylinders, then robots, each cast along all 8 rays at once (`BallFan`).
            let balls = BallFan::new(&dirs);
            for cy in &near_c[..n_near_c] {
                balls.cast(p, cy.center, cy.radius, &mut tois);
            }
            for &j in &near_r[..n_near_r] {
                balls.cast(p, here.positions[j as usize], radius, &mut tois);
            }
            for (out, &toi) in prox.iter_mut().zip(&tois) {
                *out = if toi >= reach {
                    0.0
                } else {
                    proximity_response(toi - radius, params.proximity_range)
                };
            }
        }
        let prox_noise = params.proximity_noise;
        if prox_noise > 0.0 {
            const { assert!(PROXIMITY_COUNT == 8) };
            let units = crate::rng::symmetric_units_8(noise);
            for (out, u) in prox.iter_mut().zip(units) {
                *out = (*out + prox_noise * u).clamp(0.0, 1.0);
            }
        }
    }
}

impl Reading for Proximity {
    #[inline(always)]
    fn read(column: &Vec<Real>, r: usize, k: u8, lo: Real, hi: Real) -> Real {
        clamp(column[r * PROXIMITY_COUNT + k as usize], lo, hi)
    }

    /// NOTE: the column is robot-major; walking it in chunks keeps the loop free of index
    /// arithmetic so that it vectorises.
    #[inline(always)]
    fn read_swarm(column: &Vec<Real>, k: u8, lo: Real, hi: Real, out: &mut [Real]) {
        for (o, p) in out.iter_mut().zip(column.chunks_exact(PROXIMITY_COUNT)) {
            *o = clamp(p[k as usize], lo, hi);
        }
    }
}

/// Sensor `i`'s unit direction in the robot frame: `(cos, sin)` of
/// [`PROXIMITY_ANGLES_DEG`](crate::sim::params::PROXIMITY_ANGLES_DEG)`[i]`, as [`crate::math::sin_cos`] gives them (bit patterns, so that
/// they are constants; a unit test computes them).
#[inline(always)]
fn sensor_dir(i: usize) -> Vec2 {
    let [c, s] = SENSOR_DIR_BITS[i];
    Vec2::new(Real::from_bits(c), Real::from_bits(s))
}

const SENSOR_DIR_BITS: [[u32; 2]; PROXIMITY_COUNT] = [
    [0x3f74d064, 0x3e95b1be],
    [0x3f248dbb, 0x3f441b7d],
    [0xb33bbd2e, 0x3f800000],
    [0xbf5db3d7, 0x3f000001],
    [0xbf5db3d7, 0xbf000001],
    [0xb33bbd2e, 0xbf800000],
    [0x3f248dbb, 0xbf441b7d],
    [0x3f74d064, 0xbe95b1be],
];

/// A wall box near a ray origin `o`, with the differences every ray from `o` needs.
///
/// NOTE: [`NearBox::cast`] is parry's `Aabb::cast_local_ray` (solid) operation for operation,
/// with `mins - o`, `maxs - o` (per box) and `1 / dir` (per ray) computed once instead of
/// once per ray and box: the same operations on the same `f32` values, so the same bits.
#[derive(Clone, Copy, Debug)]
struct NearBox {
    /// `mins - o`, `maxs - o` per axis.
    lo: [Real; 2],
    hi: [Real; 2],
    /// Whether `o` lies outside the box's slab on each axis (`o < mins || o > maxs`).
    out: [bool; 2],
}

impl NearBox {
    const EMPTY: NearBox = NearBox {
        lo: [0.0; 2],
        hi: [0.0; 2],
        out: [false; 2],
    };
    #[inline(always)]
    fn new(mins: Vec2, maxs: Vec2, o: Vec2) -> NearBox {
        NearBox {
            lo: [mins.x - o.x, mins.y - o.y],
            hi: [maxs.x - o.x, maxs.y - o.y],
            out: [o.x < mins.x || o.x > maxs.x, o.y < mins.y || o.y > maxs.y],
        }
    }
    /// Time of impact of a ray from `o` along `dir`, at most `max_toi`; 0 from inside.
    #[inline(always)]
    fn cast(&self, dir: &RayDir, max_toi: Real) -> Option<Real> {
        let mut tmin: Real = 0.0;
        let mut tmax = max_toi;
        for i in 0..2 {
            if dir.zero[i] {
                if self.out[i] {
                    return None;
                }
            } else {
                let mut near = self.lo[i] * dir.inv[i];
                let mut far = self.hi[i] * dir.inv[i];
                if near > far {
                    std::mem::swap(&mut near, &mut far);
                }
                tmin = tmin.max(near);
                tmax = tmax.min(far);
                if tmin > tmax {
                    return None;
                }
            }
        }
        Some(tmin)
    }
}

/// A ray direction's per-axis zero test and reciprocal (see [`NearBox`]).
struct RayDir {
    zero: [bool; 2],
    inv: [Real; 2],
}

impl RayDir {
    #[inline(always)]
    fn new(d: Vec2) -> RayDir {
        RayDir {
            zero: [d.x == 0.0, d.y == 0.0],
            inv: [1.0 / d.x, 1.0 / d.y],
        }
    }
}

/// The reciprocal directions of a robot's 8 IR rays, lane by lane (see [`NearBox::cast_fan`]).
struct RayFan {
    /// `1 / dir` per axis, then per ray.
    inv: [[Real; PROXIMITY_COUNT]; 2],
}

impl RayFan {
    /// The fan of `dirs`; `None` when a component is 0 (the lanes have no zero-axis rule).
    #[inline(always)]
    fn new(dirs: &[Vec2; PROXIMITY_COUNT]) -> Option<RayFan> {
        if dirs.iter().any(|d| d.x == 0.0 || d.y == 0.0) {
            return None;
        }
        Some(RayFan {
            inv: [dirs.map(|d| 1.0 / d.x), dirs.map(|d| 1.0 / d.y)],
        })
    }
}

/// A robot's 8 IR rays, lane by lane, for casts against discs ([`BallFan::cast`]).
struct BallFan {
    /// The directions' components and squared lengths.
    x: [Real; PROXIMITY_COUNT],
    y: [Real; PROXIMITY_COUNT],
    a: [Real; PROXIMITY_COUNT],
}

impl BallFan {
    #[inline(always)]
    fn new(dirs: &[Vec2; PROXIMITY_COUNT]) -> BallFan {
        BallFan {
            x: dirs.map(|d| d.x),
            y: dirs.map(|d| d.y),
            a: dirs.map(|d| d.length_squared()),
        }
    }
    /// parry's `ray_toi_with_ball(center, radius, ray, true)` for the ray from `o` along
    /// each direction, lowering `toi[i]` to `toi[i].min(t)` where ray `i` hits at `t`.
    ///
    /// NOTE: parry's operations on the same values (`o - center` and `c` are the same for
    /// every ray; `b` is glam's `dot`, `x * x' + y * y'`), with its branches turned into
    /// selects: every lane computes the root (NaN where there is none) and the cases pick
    /// the result, so the 8 rays run as SIMD lanes. A test compares the bits with parry's.
    #[inline(always)]
    fn cast(&self, o: Vec2, center: Vec2, radius: Real, toi: &mut [Real; PROXIMITY_COUNT]) {
        let dc = o - center;
        let c = dc.length_squared() - radius * radius;
        for (i, toi) in toi.iter_mut().enumerate() {
            let a = self.a[i];
            let b = dc.x * self.x[i] + dc.y * self.y[i];
            let delta = b * b - a * c;
            let t = (-b - delta.sqrt()) / a;
            // Inside (`t <= 0`, solid): 0; a NaN root stays NaN, which `min` ignores.
            let t = if t <= 0.0 { 0.0 } else { t };
            // A zero direction: a hit at 0 unless outside; else no hit when outside and
            // heading away, or without a root.
            let (hit, t) = if a == 0.0 {
                (c <= 0.0 || c.is_nan(), 0.0)
            } else {
                (!((c > 0.0 && b > 0.0) || delta < 0.0), t)
            };
            *toi = if hit { toi.min(t) } else { *toi };
        }
    }
}

impl NearBox {
    /// [`NearBox::cast`] of every ray of `fan`, lowering `toi[i]` to ray `i`'s time of impact
    /// where it hits.
    ///
    /// NOTE: the same operations on the same values as `cast` per ray (no zero component, so
    /// no zero-axis branch), with the early returns turned into a hit flag: once `tmin >
    /// tmax` the later `max`/`min` keep it so, so the flag and the returned `tmin` agree with
    /// `cast` (a test compares the bits). Without branches the 8 rays run as SIMD lanes.
    #[inline(always)]
    fn cast_fan(&self, fan: &RayFan, toi: &mut [Real; PROXIMITY_COUNT]) {
        for (i, t) in toi.iter_mut().enumerate() {
            let mut tmin: Real = 0.0;
            let mut tmax = *t;
            let mut hit = true;
            for axis in 0..2 {
                let inv = fan.inv[axis][i];
                let near = self.lo[axis] * inv;
                let far = self.hi[axis] * inv;
                let (near, far) = if near > far { (far, near) } else { (near, far) };
                tmin = tmin.max(near);
                tmax = tmax.min(far);
                // `!(tmin > tmax)`, as `cast` tests it: neither is ever NaN (`max`/`min`
                // keep the non-NaN operand, and both start as numbers).
                hit &= tmin <= tmax;
            }
            *t = if hit { tmin } else { *t };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::params::PROXIMITY_ANGLES_DEG;
    use parry2d::query::{Ray, RayCast};
    use rand::RngExt;

    #[test]
    fn sensor_directions_are_those_of_the_angles() {
        let want = PROXIMITY_ANGLES_DEG.map(|a| {
            let (s, c) = crate::math::sin_cos(a.to_radians());
            [c.to_bits(), s.to_bits()]
        });
        assert_eq!(
            SENSOR_DIR_BITS,
            want,
            "{}",
            want.map(|[c, s]| format!("[{c:#010x}, {s:#010x}]"))
                .join(", ")
        );
    }

    #[test]
    fn reach_lists_hold_every_wall_and_cylinder_the_cull_keeps() {
        // At random positions (inside the arena, at cell edges and outside it), the cull of
        // the cell's reach lists keeps exactly the walls and cylinders, in order, that the
        // cull of the cell's whole lists keeps; and the lists are shorter. Two arenas of
        // walls on and off the cells' edges and cylinders (the spec built here: the module
        // `testing` is above this one).
        use crate::sim::world_spec::{BlobId, BlobSpec, CylinderSpec, Rect, WorldSpec};
        let mut rng = crate::rng::derive(3, &[16]);
        let mut u = |s: Real| s * rng.random::<Real>();
        let rect = |x0: Real, y0: Real, x1: Real, y1: Real| Rect {
            min: Vec2::new(x0, y0),
            max: Vec2::new(x1, y1),
        };
        let arena =
            |name: &str, side: Real, walls: Vec<Rect>, cylinders: &[(Real, Real)]| WorldSpec {
                name: name.into(),
                size: Vec2::splat(side),
                walls,
                rooms: Vec::new(),
                blobs: vec![BlobSpec {
                    name: "O".into(),
                    rgb: [200, 0, 0],
                    landmark: false,
                }],
                paint: Vec::new(),
                cylinders: cylinders
                    .iter()
                    .map(|&(x, y)| CylinderSpec {
                        center: Vec2::new(x, y),
                        radius: 0.1,
                        blob: BlobId(0),
                    })
                    .collect(),
                placements: Vec::new(),
                target: None,
                start: rect(0.2, 0.2, side - 0.2, side - 0.2),
            };
        let specs = [
            arena(
                "rooms",
                10.0,
                vec![
                    rect(4.975, 0.0, 5.025, 2.0),
                    rect(4.975, 3.0, 5.025, 10.0),
                    rect(0.0, 4.975, 7.0, 5.025),
                ],
                &[(2.0, 2.0), (7.3, 6.1), (8.05, 1.5), (1.5, 8.6)],
            ),
            arena(
                "offset",
                6.0,
                vec![rect(1.13, 0.0, 1.2, 4.4), rect(2.0, 3.71, 6.0, 3.77)],
                &[(3.3, 1.27), (4.6, 4.9)],
            ),
        ];
        for (spec, robots) in specs.iter().map(|s| (s, 6)) {
            for range in [0.05, 0.3] {
                let params = SimParams {
                    proximity_range: range,
                    ..SimParams::default()
                };
                let mut world_rng = crate::rng::derive(1, &[crate::rng::stream::WORLD]);
                let world = World::build_with(spec, robots, &params, &mut world_rng).unwrap();
                let mut world = world;
                world.reindex_for(&params);
                let reach = reach_lists(&world, &params);
                let r = params.robot_radius + params.proximity_range;
                let (mut kept, mut listed, mut whole) = (0, 0, 0);
                for k in 0..40_000 {
                    let mut p = Vec2::new(u(world.size.x + 1.0) - 0.5, u(world.size.y + 1.0) - 0.5);
                    if k % 4 == 0 {
                        p = (p * 2.0).round() / 2.0;
                    }
                    let cell = world.index.dims.index(p);
                    let walls = |b: &Aabb| (p - p.clamp(b.mins, b.maxs)).length_squared() <= r * r;
                    let cyls = |c: Vec2, radius: Real| {
                        (c - p).length_squared() <= (r + radius) * (r + radius)
                    };
                    let want_w: Vec<Aabb> = world
                        .index
                        .walls
                        .get(cell)
                        .iter()
                        .map(|&w| world.walls[w as usize])
                        .filter(walls)
                        .collect();
                    let want_c: Vec<ReachCylinder> = world
                        .index
                        .cylinders
                        .get(cell)
                        .iter()
                        .map(|&k| &world.cylinders[k as usize])
                        .filter(|cy| cyls(cy.center, cy.radius))
                        .map(|cy| ReachCylinder {
                            center: cy.center,
                            radius: cy.radius,
                        })
                        .collect();
                    let (rw, rc) = reach.view().get(cell);
                    let got_w: Vec<Aabb> = rw.iter().copied().filter(walls).collect();
                    let got_c: Vec<ReachCylinder> = rc
                        .iter()
                        .copied()
                        .filter(|c| cyls(c.center, c.radius))
                        .collect();
                    assert_eq!(got_w, want_w, "{p}");
                    assert_eq!(got_c, want_c, "{p}");
                    kept += want_w.len() + want_c.len();
                    listed += rw.len() + rc.len();
                    whole +=
                        world.index.walls.get(cell).len() + world.index.cylinders.get(cell).len();
                }
                assert!(kept > 1000, "{kept}");
                if range < 0.1 {
                    assert!(listed * 4 < whole * 3, "{listed} of {whole}");
                }
            }
        }
    }

    #[test]
    fn ball_fan_matches_parry_bit_for_bit() {
        use parry2d::query::details::ray_toi_with_ball;
        let mut rng = crate::rng::derive(3, &[17]);
        let mut u = |s: Real| s * (2.0 * rng.random::<Real>() - 1.0);
        let mut hits = 0;
        for k in 0..20_000 {
            let o = Vec2::new(u(0.2), u(0.2));
            let heading = u(4.0);
            let mut dirs: [Vec2; PROXIMITY_COUNT] = std::array::from_fn(|i| {
                let (s, c) = crate::math::sin_cos(heading + i as Real * 0.8);
                Vec2::new(c, s)
            });
            if k % 13 == 0 {
                dirs[k % 8] = Vec2::ZERO;
            }
            if k % 17 == 0 {
                dirs[(k + 3) % 8] = Vec2::new(Real::NAN, 0.5);
            }
            let center = match k % 7 {
                0 => o,
                1 => o + dirs[1] * 0.05,
                _ => Vec2::new(u(0.2), u(0.2)),
            };
            let radius = if k % 11 == 0 { 0.0 } else { u(0.1).abs() };
            let start: [Real; PROXIMITY_COUNT] = std::array::from_fn(|_| u(0.2).abs());
            let mut lanes = start;
            BallFan::new(&dirs).cast(o, center, radius, &mut lanes);
            for i in 0..PROXIMITY_COUNT {
                let mut want = start[i];
                if let (_, Some(t)) = ray_toi_with_ball(center, radius, &Ray::new(o, dirs[i]), true)
                {
                    want = want.min(t);
                }
                assert_eq!(
                    want.to_bits(),
                    lanes[i].to_bits(),
                    "{o} {center} {radius} {i}"
                );
                hits += usize::from(want < start[i]);
            }
        }
        assert!(hits > 10_000, "{hits}");
    }

    #[test]
    fn near_box_cast_matches_parry_bit_for_bit() {
        use parry2d::bounding_volume::Aabb;
        let mut rng = crate::rng::derive(3, &[14]);
        let mut u = |s: Real| s * (2.0 * rng.random::<Real>() - 1.0);
        let mut hits = 0;
        for k in 0..20_000 {
            let a = Vec2::new(u(0.3), u(0.3));
            let b = a + Vec2::new(u(0.2).abs(), u(0.2).abs());
            let b = if k % 7 == 0 { Vec2::new(a.x, b.y) } else { b };
            let aabb = Aabb::new(a, b);
            // Origins on the box's edges and inside it now and then; axis-aligned and
            // zero-component directions too.
            let o = match k % 5 {
                0 => Vec2::new(a.x, u(0.3)),
                1 => (a + b) * 0.5,
                _ => Vec2::new(u(0.4), u(0.4)),
            };
            let d = match k % 11 {
                0 => Vec2::new(1.0, 0.0),
                1 => Vec2::new(0.0, -1.0),
                2 => Vec2::new(-0.0, 0.5),
                _ => {
                    let (s, c) = crate::math::sin_cos(u(4.0));
                    Vec2::new(c, s)
                }
            };
            let max = u(0.1).abs() + 0.01;
            let want = aabb.cast_local_ray(&Ray::new(o, d), max, true);
            let got = NearBox::new(a, b, o).cast(&RayDir::new(d), max);
            assert_eq!(
                want.map(Real::to_bits),
                got.map(Real::to_bits),
                "{a} {b} {o} {d}"
            );
            hits += usize::from(want.is_some());
        }
        assert!(hits > 1000 && hits < 19_000, "{hits}");
    }

    #[test]
    fn ray_fan_matches_ray_by_ray_casts_bit_for_bit() {
        let mut rng = crate::rng::derive(3, &[15]);
        let mut u = |s: Real| s * (2.0 * rng.random::<Real>() - 1.0);
        let mut hits = 0;
        for _ in 0..5_000 {
            let o = Vec2::new(u(0.3), u(0.3));
            let boxes: Vec<NearBox> = (0..4)
                .map(|_| {
                    let a = Vec2::new(u(0.3), u(0.3));
                    let b = a + Vec2::new(u(0.2).abs(), u(0.2).abs());
                    NearBox::new(a, b, o)
                })
                .collect();
            let heading = u(4.0);
            let dirs: [Vec2; PROXIMITY_COUNT] = std::array::from_fn(|i| {
                let (s, c) = crate::math::sin_cos(heading + i as Real * 0.8);
                Vec2::new(c, s)
            });
            let Some(fan) = RayFan::new(&dirs) else {
                continue;
            };
            let reach = u(0.1).abs() + 0.01;
            let mut lanes = [reach; PROXIMITY_COUNT];
            for b in &boxes {
                b.cast_fan(&fan, &mut lanes);
            }
            for (d, lane) in dirs.iter().zip(lanes) {
                let dir = RayDir::new(*d);
                let mut toi = reach;
                for b in &boxes {
                    if let Some(t) = b.cast(&dir, toi) {
                        toi = t;
                    }
                }
                assert_eq!(toi.to_bits(), lane.to_bits(), "{o} {d}");
                hits += usize::from(toi < reach);
            }
        }
        assert!(hits > 1000, "{hits}");
    }
}
