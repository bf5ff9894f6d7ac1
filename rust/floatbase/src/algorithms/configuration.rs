//! The configuration space as a Lie group: `q ⊕ v` and `q₁ ⊖ q₀`, joint by joint.
//!
//! Free flyer: `M(q ⊕ v) = M(q) · exp₆(v)` with the SE(3) exponential (so `v` is a body twist) and
//! `q₁ ⊖ q₀ = log₆(M(q₀)⁻¹ M(q₁))`; continuous joints rotate `(cos θ, sin θ)`; the others add.

use crate::model::{JointKind, Model};
use crate::spatial::{skew, Mat3, Vec3};
use nalgebra::{Quaternion, UnitQuaternion};

/// `V(ω) = I + (1 − cos θ)/θ² [ω]× + (θ − sin θ)/θ³ [ω]×²`, the left Jacobian of SO(3) (series near 0).
fn so3_left_jacobian(w: &Vec3) -> Mat3 {
    let t2 = w.norm_squared();
    let t = t2.sqrt();
    let (b, c) = if t < 1e-4 {
        (0.5 - t2 / 24.0, 1.0 / 6.0 - t2 / 120.0)
    } else {
        ((1.0 - t.cos()) / t2, (t - t.sin()) / (t2 * t))
    };
    let wx = skew(w);
    Mat3::identity() + wx * b + wx * wx * c
}

/// `V(ω)⁻¹ = I − ½[ω]× + (1/θ²)(1 − θ sin θ / (2(1 − cos θ))) [ω]×²`.
fn so3_left_jacobian_inv(w: &Vec3) -> Mat3 {
    let t2 = w.norm_squared();
    let t = t2.sqrt();
    let c = if t < 1e-4 { 1.0 / 12.0 + t2 / 720.0 } else { (1.0 - t * t.sin() / (2.0 * (1.0 - t.cos()))) / t2 };
    let wx = skew(w);
    Mat3::identity() - wx * 0.5 + wx * wx * c
}

#[inline]
fn quat(q: &[f64]) -> UnitQuaternion<f64> {
    UnitQuaternion::new_normalize(Quaternion::new(q[3], q[0], q[1], q[2]))
}

/// `q ⊕ v dt` into `out` (`nq`).
pub fn integrate(model: &Model, q: &[f64], v: &[f64], dt: f64, out: &mut [f64]) {
    for j in &model.joints[1..] {
        let (iq, iv) = (j.idx_q, j.idx_v);
        match j.kind {
            JointKind::FreeFlyer => {
                let lin = Vec3::new(v[iv], v[iv + 1], v[iv + 2]) * dt;
                let ang = Vec3::new(v[iv + 3], v[iv + 4], v[iv + 5]) * dt;
                let q0 = quat(&q[iq + 3..iq + 7]);
                let p = Vec3::new(q[iq], q[iq + 1], q[iq + 2]) + q0 * (so3_left_jacobian(&ang) * lin);
                let mut r = (q0 * UnitQuaternion::from_scaled_axis(ang)).into_inner();
                if r.coords.dot(&q0.coords) < 0.0 {
                    r = -r; // keep the hemisphere of q, as Pinocchio does
                }
                out[iq..iq + 3].copy_from_slice(p.as_slice());
                out[iq + 3..iq + 7].copy_from_slice(&[r.i, r.j, r.k, r.w]);
            }
            JointKind::RevoluteUnbounded(_) => {
                let (s, c) = (v[iv] * dt).sin_cos();
                let (c0, s0) = (q[iq], q[iq + 1]);
                let (c1, s1) = (c0 * c - s0 * s, s0 * c + c0 * s);
                let n = (c1 * c1 + s1 * s1).sqrt();
                out[iq] = c1 / n;
                out[iq + 1] = s1 / n;
            }
            JointKind::Revolute(_) | JointKind::Prismatic(_) => out[iq] = q[iq] + v[iv] * dt,
            JointKind::Universe => {}
        }
    }
}

/// The velocity `v` with `q₀ ⊕ v = q₁` into `out` (`nv`).
pub fn difference(model: &Model, q0: &[f64], q1: &[f64], out: &mut [f64]) {
    for j in &model.joints[1..] {
        let (iq, iv) = (j.idx_q, j.idx_v);
        match j.kind {
            JointKind::FreeFlyer => {
                let r0 = quat(&q0[iq + 3..iq + 7]);
                let r1 = quat(&q1[iq + 3..iq + 7]);
                let dp = Vec3::new(q1[iq] - q0[iq], q1[iq + 1] - q0[iq + 1], q1[iq + 2] - q0[iq + 2]);
                let rel = r0.inverse() * r1;
                let w = rel.scaled_axis();
                let lin = so3_left_jacobian_inv(&w) * (r0.inverse() * dp);
                out[iv..iv + 3].copy_from_slice(lin.as_slice());
                out[iv + 3..iv + 6].copy_from_slice(w.as_slice());
            }
            JointKind::RevoluteUnbounded(_) => {
                let (c0, s0, c1, s1) = (q0[iq], q0[iq + 1], q1[iq], q1[iq + 1]);
                out[iv] = (c0 * s1 - s0 * c1).atan2(c0 * c1 + s0 * s1);
            }
            JointKind::Revolute(_) | JointKind::Prismatic(_) => out[iv] = q1[iq] - q0[iq],
            JointKind::Universe => {}
        }
    }
}

/// A configuration drawn from `rand01` (uniform on [0, 1)): bounded joints uniform within their limits,
/// unbounded ones in `[−π, π]` (or `[−1, 1]` m), the base position in `[−1, 1]³` and a uniform orientation.
pub fn random_configuration(model: &Model, mut rand01: impl FnMut() -> f64, out: &mut [f64]) {
    for j in &model.joints[1..] {
        let iq = j.idx_q;
        match j.kind {
            JointKind::FreeFlyer => {
                for k in 0..3 {
                    out[iq + k] = 2.0 * rand01() - 1.0;
                }
                // Shoemake's uniform unit quaternion.
                let (u1, u2, u3) = (rand01(), rand01() * std::f64::consts::TAU, rand01() * std::f64::consts::TAU);
                let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
                out[iq + 3..iq + 7].copy_from_slice(&[a * u2.sin(), a * u2.cos(), b * u3.sin(), b * u3.cos()]);
            }
            JointKind::RevoluteUnbounded(_) => {
                let t = (2.0 * rand01() - 1.0) * std::f64::consts::PI;
                out[iq] = t.cos();
                out[iq + 1] = t.sin();
            }
            JointKind::Revolute(_) | JointKind::Prismatic(_) => {
                let (lo, hi) = (model.lower_limit[iq], model.upper_limit[iq]);
                let span = if matches!(j.kind, JointKind::Revolute(_)) { std::f64::consts::PI } else { 1.0 };
                let (lo, hi) = (if lo.is_finite() { lo } else { -span }, if hi.is_finite() { hi } else { span });
                out[iq] = lo + (hi - lo) * rand01();
            }
            JointKind::Universe => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{max_abs_diff, random_state, random_tree, Rng};

    #[test]
    fn integrate_of_difference_is_identity() {
        let model = random_tree(31, 12, true);
        let mut rng = Rng::new(3);
        for _ in 0..50 {
            let (q0, _) = random_state(&model, &mut rng);
            let (q1, _) = random_state(&model, &mut rng);
            let mut v = vec![0.0; model.nv];
            difference(&model, &q0, &q1, &mut v);
            let mut q = vec![0.0; model.nq];
            integrate(&model, &q0, &v, 1.0, &mut q);
            // Quaternions compare up to sign.
            let j = &model.joints[1];
            let dot: f64 = (3..7).map(|k| q[j.idx_q + k] * q1[j.idx_q + k]).sum();
            if dot < 0.0 {
                for k in 3..7 {
                    q[j.idx_q + k] = -q[j.idx_q + k];
                }
            }
            assert!(max_abs_diff(&q, &q1) < 1e-9, "{}", max_abs_diff(&q, &q1));
        }
    }

    #[test]
    fn difference_of_integrate_is_identity() {
        let model = random_tree(32, 12, true);
        let mut rng = Rng::new(4);
        for _ in 0..50 {
            let (q0, v) = random_state(&model, &mut rng);
            let v: Vec<f64> = v.iter().map(|x| x * 0.5).collect(); // rotations below π
            let mut q1 = vec![0.0; model.nq];
            integrate(&model, &q0, &v, 1.0, &mut q1);
            let mut d = vec![0.0; model.nv];
            difference(&model, &q0, &q1, &mut d);
            assert!(max_abs_diff(&d, &v) < 1e-9, "{}", max_abs_diff(&d, &v));
        }
    }
}
