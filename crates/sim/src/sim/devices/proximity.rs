//! `proximity(i)`: the e-puck's eight IR proximity sensors ps0..ps7, 0 far to 1 touching.
//!
//! Each sensor is a ray from the robot's centre along its angle
//! ([`PROXIMITY_ANGLES_DEG`](crate::sim::params::PROXIMITY_ANGLES_DEG)); the reading is the study's IR response
//! ([`proximity_response`]) of the free distance to the nearest wall, cylinder or robot
//! along it, plus uniform noise ([`SimParams::proximity_noise`](crate::sim::SimParams)).

use parry2d::query::{Ray, details::ray_toi_with_ball};

use super::{Class, DeviceRow, Here, Index, Reading, Sense, Sensed, Unit, clamp, per_robot};
use crate::math::{Real, Vec2};
use crate::rng::Rng;
use crate::sim::params::proximity_response;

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

/// The obstacles one robot's rays are cast against: other robots, walls (with the ray
/// origin's differences), cylinders.
pub struct Candidates {
    robots: [u32; NEAR_CAP],
    walls: [NearBox; NEAR_CAP],
    cylinders: [u32; NEAR_CAP],
}

impl Default for Candidates {
    fn default() -> Candidates {
        Candidates {
            robots: [0; NEAR_CAP],
            walls: [NearBox::EMPTY; NEAR_CAP],
            cylinders: [0; NEAR_CAP],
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
        let (p, params, world) = (here.pos, here.params, here.world);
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
        for &w in here.walls {
            let b = &world.walls[w as usize];
            if n_near_w < NEAR_CAP && (p - p.clamp(b.mins, b.maxs)).length_squared() <= reach2 {
                near_w[n_near_w] = NearBox::new(b.mins, b.maxs, p);
                n_near_w += 1;
            }
        }
        let mut n_near_c = 0;
        for &k in here.cylinders {
            let cy = &world.cylinders[k as usize];
            let lim = reach + cy.radius;
            if n_near_c < NEAR_CAP && (cy.center - p).length_squared() <= lim * lim {
                near_c[n_near_c] = k;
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
            for ((out, d), &toi) in prox.iter_mut().zip(dirs).zip(&tois) {
                let ray = Ray::new(p, d);
                let mut toi = toi;
                for &k in &near_c[..n_near_c] {
                    let cy = &world.cylinders[k as usize];
                    if let (_, Some(t)) = ray_toi_with_ball(cy.center, cy.radius, &ray, true) {
                        toi = toi.min(t);
                    }
                }
                for &j in &near_r[..n_near_r] {
                    if let (_, Some(t)) =
                        ray_toi_with_ball(here.positions[j as usize], radius, &ray, true)
                    {
                        toi = toi.min(t);
                    }
                }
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
    use parry2d::query::RayCast;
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
