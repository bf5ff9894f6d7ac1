//! Recursive Newton–Euler inverse dynamics (Featherstone 2008, §5.3), in local frames:
//! `vᵢ = ⁱX_λ v_λ + S q̇ᵢ`, `aᵢ = ⁱX_λ a_λ + S q̈ᵢ + vᵢ × S q̇ᵢ` (`a₀ = −g`),
//! `fᵢ = Iᵢ aᵢ + vᵢ ×* Iᵢ vᵢ`, then leaves first `τᵢ = Sᵀ fᵢ`, `f_λ += ^λX*ᵢ fᵢ`.

use super::kinematics::joint_motion;
use crate::model::{Data, JointKind, Model};
use crate::spatial::{Force, Motion};

/// `τ = M(q) a + h(q, v)` into `data.tau`.
pub fn rnea(model: &Model, data: &mut Data, q: &[f64], v: &[f64], a: &[f64]) {
    debug_assert!(q.len() == model.nq && v.len() == model.nv && a.len() == model.nv);
    placements(model, data, q);
    newton_euler_from_placements(model, data, v, Some(a));
}

/// The nonlinear effects `h(q, v) = C(q, v) v + g(q)` (RNEA with `a = 0`) into `data.tau`.
pub fn nonlinear_effects(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) {
    debug_assert!(q.len() == model.nq && v.len() == model.nv);
    placements(model, data, q);
    newton_euler_from_placements(model, data, v, None);
}

#[inline(always)]
fn placements(model: &Model, data: &mut Data, q: &[f64]) {
    for i in 1..model.njoints() {
        let j = &model.joints[i];
        data.li_m_i[i] = j.kind.local_placement(&j.placement, &q[j.idx_q..]);
    }
}

/// The two RNEA passes from the local placements `data.li_m_i` already computed for `q`.
#[inline(always)]
pub(crate) fn newton_euler_from_placements(model: &Model, data: &mut Data, v: &[f64], a: Option<&[f64]>) {
    newton_euler_passes::<false>(model, data, v, a);
}

/// [`newton_euler_from_placements`] with `a = 0` that also keeps the accelerations without gravity in
/// `data.a_drift` (what `forward_kinematics_vel` at `q̈ = 0` gives, bit for bit).
pub(crate) fn newton_euler_with_drift(model: &Model, data: &mut Data, v: &[f64]) {
    newton_euler_passes::<true>(model, data, v, None);
}

const ZERO_VELOCITY: [f64; 6] = [0.0; 6];

#[inline(always)]
fn newton_euler_passes<const DRIFT: bool>(model: &Model, data: &mut Data, v: &[f64], a: Option<&[f64]>) {
    if DRIFT {
        data.a_drift[0] = Motion::zero();
    }
    let n = model.njoints();
    data.v[0] = Motion::zero();
    data.a[0] = Motion::new(-model.gravity, crate::spatial::Vec3::zeros());
    for i in 1..n {
        let j = &model.joints[i];
        let li = data.li_m_i[i];
        let vj = joint_motion(&j.kind, &v[j.idx_v..]);
        let vi = li.act_inv_motion(&data.v[j.parent]) + vj;
        let mut ai = li.act_inv_motion(&data.a[j.parent]) + vi.cross(&vj);
        if let Some(a) = a {
            ai += joint_motion(&j.kind, &a[j.idx_v..]);
        }
        if DRIFT {
            // As forward_kinematics_vel: X a_λ + S q̈ (q̈ = 0) + v × S q̇.
            data.a_drift[i] = li.act_inv_motion(&data.a_drift[j.parent]) + joint_motion(&j.kind, &ZERO_VELOCITY) + vi.cross(&vj);
        }
        let y = &model.inertias[i];
        data.f[i] = y.mul_motion(&ai) + vi.cross_force(&y.mul_motion(&vi));
        data.v[i] = vi;
        data.a[i] = ai;
    }
    for i in (1..n).rev() {
        let j = &model.joints[i];
        let f = data.f[i];
        match j.kind {
            JointKind::FreeFlyer => {
                let t = &mut data.tau[j.idx_v..j.idx_v + 6];
                t[..3].copy_from_slice(f.lin.as_slice());
                t[3..].copy_from_slice(f.ang.as_slice());
            }
            JointKind::Prismatic(ax) => data.tau[j.idx_v] = ax.vector().dot(&f.lin),
            JointKind::Revolute(ax) | JointKind::RevoluteUnbounded(ax) => data.tau[j.idx_v] = ax.vector().dot(&f.ang),
            JointKind::Universe => {}
        }
        if j.parent != 0 {
            let fp: Force = data.li_m_i[i].act_force(&f);
            data.f[j.parent] += fp;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::{crba, integrate};
    use crate::testing::{random_state, random_tree, Rng};
    use nalgebra::{DMatrix, DVector};

    /// `M(q ⊕ εv)` for the central difference of `Ṁ` along `v`.
    fn mass_at(model: &Model, data: &mut Data, q: &[f64], v: &[f64], eps: f64) -> DMatrix<f64> {
        let mut qe = vec![0.0; model.nq];
        integrate(model, q, v, eps, &mut qe);
        crba(model, data, &qe);
        data.mass_matrix.clone()
    }

    fn coriolis(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> DVector<f64> {
        // C(q, v) v = h(q, v) − g(q).
        nonlinear_effects(model, data, q, v);
        let h = DVector::from_column_slice(&data.tau);
        nonlinear_effects(model, data, q, &vec![0.0; model.nv]);
        h - DVector::from_column_slice(&data.tau)
    }

    #[test]
    fn nonlinear_effects_is_rnea_at_zero_acceleration() {
        let model = random_tree(7, 12, true);
        let mut data = Data::new(&model);
        let (q, v) = random_state(&model, &mut Rng::new(1));
        rnea(&model, &mut data, &q, &v, &vec![0.0; model.nv]);
        let t = data.tau.clone();
        nonlinear_effects(&model, &mut data, &q, &v);
        assert_eq!(t, data.tau);
    }

    #[test]
    fn mdot_minus_two_c_is_skew_symmetric() {
        // Fixed base, v = q̇: with the Christoffel C, C(q, v) w is the symmetric polarization of the
        // quadratic c(v) = C(q, v) v, so C(q, v) eⱼ = ½ (c(v + eⱼ) − c(v − eⱼ)).
        let model = random_tree(11, 10, false);
        let mut data = Data::new(&model);
        let mut rng = Rng::new(5);
        for _ in 0..5 {
            let (q, v) = random_state(&model, &mut rng);
            let n = model.nv;
            let mut c = DMatrix::zeros(n, n);
            for j in 0..n {
                let mut vp = v.clone();
                let mut vm = v.clone();
                vp[j] += 1.0;
                vm[j] -= 1.0;
                let col = (coriolis(&model, &mut data, &q, &vp) - coriolis(&model, &mut data, &q, &vm)) * 0.25;
                c.set_column(j, &col);
            }
            let eps = 1e-6;
            let mdot = (mass_at(&model, &mut data, &q, &v, eps) - mass_at(&model, &mut data, &q, &v, -eps)) / (2.0 * eps);
            let n_mat = &mdot - &c * 2.0;
            assert!((&n_mat + n_mat.transpose()).norm() < 1e-6 * (1.0 + mdot.norm()), "Ṁ − 2C not skew: {}", (&n_mat + n_mat.transpose()).norm());
        }
    }

    #[test]
    fn power_balance_on_a_floating_base() {
        // vᵀ (Ṁ − 2C) v = 0 holds with quasi-velocities too (it is d/dt of the kinetic energy).
        let model = random_tree(12, 10, true);
        let mut data = Data::new(&model);
        let mut rng = Rng::new(6);
        for _ in 0..5 {
            let (q, v) = random_state(&model, &mut rng);
            let eps = 1e-6;
            let mdot = (mass_at(&model, &mut data, &q, &v, eps) - mass_at(&model, &mut data, &q, &v, -eps)) / (2.0 * eps);
            let vv = DVector::from_column_slice(&v);
            let cv = coriolis(&model, &mut data, &q, &v);
            let lhs = vv.dot(&(&mdot * &vv));
            let rhs = 2.0 * vv.dot(&cv);
            assert!((lhs - rhs).abs() < 1e-6 * (1.0 + lhs.abs()), "{lhs} vs {rhs}");
        }
    }
}
