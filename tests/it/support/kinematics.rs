//! Closed-form differential-drive kinematics: the oracle for the odometry tests.

/// The pose `(x, y, heading)` after `t` s of constant wheel speeds `vl`, `vr` on wheelbase
/// `base`, from the origin heading along x.
pub fn arc(vl: f64, vr: f64, base: f64, t: f64) -> (f64, f64, f64) {
    let v = (vl + vr) / 2.0;
    let w = (vr - vl) / base;
    if w.abs() < 1e-12 {
        return (v * t, 0.0, 0.0);
    }
    let th = w * t;
    (v / w * th.sin(), v / w * (1.0 - th.cos()), th)
}
