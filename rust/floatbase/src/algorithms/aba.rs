//! Articulated-body algorithm (Featherstone 2008, §7.3), in the world frame (as Pinocchio 3's
//! `Convention::WORLD`), so articulated inertias pass to the parent without a frame change.
//!
//! With world motion columns `S`, bias `cᵢ = v_λ × vᵢ` (the rate of `⁰Sᵢ q̇ᵢ`), body inertia `Yᵢ`:
//! 1. `vᵢ = v_λ + S q̇ᵢ`, `I^Aᵢ = Yᵢ`, `p^Aᵢ = vᵢ ×* Yᵢ vᵢ`;
//! 2. leaves first: `U = I^A S`, `D = Sᵀ U`, `u = τ − Sᵀ p^A`,
//!    `I^A_λ += I^A − U D⁻¹ Uᵀ`, `p^A_λ += p^A + (I^A − U D⁻¹ Uᵀ) c + U D⁻¹ u`;
//! 3. root first, `a₀ = −g`: `q̈ = D⁻¹ (u − Uᵀ (a_λ + c))`, `aᵢ = a_λ + c + S q̈`.
//! A free-flyer root has `S = ⁰X_base` invertible, so `a_base = (I^A)⁻¹ (⁰X*_base τ_base − p^A)`
//! and `q̈_base = ᵇX₀ (a_base − a₀)`.

use super::jacobian::update_joint_subspace;
use crate::model::{Data, JointKind, Model};
use crate::spatial::{Force, Mat6, Motion, Vec3};

/// Forward dynamics `q̈ = M⁻¹ (τ − h)` into `data.ddq`.
pub fn aba(model: &Model, data: &mut Data, q: &[f64], v: &[f64], tau: &[f64]) {
    debug_assert!(q.len() == model.nq && v.len() == model.nv && tau.len() == model.nv);
    let n = model.njoints();
    for i in 1..n {
        let j = &model.joints[i];
        let li = j.kind.local_placement(&j.placement, &q[j.idx_q..]);
        data.li_m_i[i] = li;
        data.o_m_i[i] = if j.parent == 0 { li } else { data.o_m_i[j.parent].compose(&li) };
        update_joint_subspace(model, data, i);
        let vp = if j.parent == 0 { Motion::zero() } else { data.ov[j.parent] };
        let mut vi = vp;
        for k in j.idx_v..j.idx_v + j.nv() {
            vi += data.o_s[k] * v[k];
        }
        data.c[i] = vp.cross(&vi);
        data.ov[i] = vi;
        let y = Data::world_inertia(&mut data.rot_com, model, i, &data.o_m_i[i]);
        data.o_y[i] = y;
        data.yaba[i] = y.matrix();
        data.pa[i] = vi.cross_force(&y.mul_motion(&vi)).to_vec6();
    }
    for i in (1..n).rev() {
        let j = &model.joints[i];
        if j.kind == JointKind::FreeFlyer {
            continue; // the root is solved in the third pass
        }
        let k = j.idx_v;
        let s = data.o_s[k].to_vec6();
        let ia = data.yaba[i];
        let uc = ia * s;
        let d_inv = 1.0 / s.dot(&uc);
        let u = tau[k] - s.dot(&data.pa[i]);
        data.u_col[k] = uc;
        data.d_inv[k] = d_inv;
        data.u[k] = u;
        if j.parent != 0 {
            let ia_a: Mat6 = ia - (uc * d_inv) * uc.transpose();
            let pa = data.pa[i] + ia_a * data.c[i].to_vec6() + uc * (d_inv * u);
            data.yaba[j.parent] += ia_a;
            data.pa[j.parent] += pa;
        }
    }
    let a0 = Motion::new(-model.gravity, Vec3::zeros());
    for i in 1..n {
        let j = &model.joints[i];
        let ap = if j.parent == 0 { a0 } else { data.oa[j.parent] };
        if j.kind == JointKind::FreeFlyer {
            let o = data.o_m_i[i];
            let t = &tau[j.idx_v..j.idx_v + 6];
            let f = o.act_force(&Force::new(Vec3::new(t[0], t[1], t[2]), Vec3::new(t[3], t[4], t[5]))).to_vec6() - data.pa[i];
            let ai = match data.yaba[i].cholesky() {
                Some(ch) => Motion::from_vec6(&ch.solve(&f)),
                None => Motion::new(Vec3::repeat(f64::NAN), Vec3::repeat(f64::NAN)),
            };
            let qdd = o.act_inv_motion(&(ai - ap));
            data.ddq[j.idx_v..j.idx_v + 3].copy_from_slice(qdd.lin.as_slice());
            data.ddq[j.idx_v + 3..j.idx_v + 6].copy_from_slice(qdd.ang.as_slice());
            data.oa[i] = ai;
        } else {
            let k = j.idx_v;
            let a = ap + data.c[i];
            let qdd = data.d_inv[k] * (data.u[k] - data.u_col[k].dot(&a.to_vec6()));
            data.ddq[k] = qdd;
            data.oa[i] = a + data.o_s[k] * qdd;
        }
    }
}


#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::rnea;
    use crate::testing::{max_abs_diff, random_state, random_tree, Rng, RngExt};

    #[test]
    fn aba_inverts_rnea() {
        for (seed, floating) in [(21, true), (22, false), (23, true)] {
            let model = random_tree(seed, 16, floating);
            let mut data = Data::new(&model);
            let mut rng = Rng::new(seed);
            for _ in 0..20 {
                let (q, v) = random_state(&model, &mut rng);
                let a = rng.vec(model.nv, -3.0, 3.0);
                rnea(&model, &mut data, &q, &v, &a);
                let tau = data.tau.clone();
                aba(&model, &mut data, &q, &v, &tau);
                assert!(max_abs_diff(&data.ddq, &a) < 1e-8, "{}", max_abs_diff(&data.ddq, &a));
            }
        }
    }
}
