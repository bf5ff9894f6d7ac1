//! Composite rigid-body algorithm (Featherstone 2008, §6.2), in the world frame as Pinocchio 3 does:
//! `Y_c,i = Σ_{k ∈ subtree(i)} ⁰Y_k`, and for `j` on the path from `i` to the root
//! `M[j, i] = ⁰S_jᵀ (Y_c,i ⁰S_i)`. World-frame composites add without frame changes.

use super::jacobian::update_joint_subspace;
use crate::model::{Data, Model};

/// The joint-space inertia matrix `M(q)` into `data.mass_matrix` (both triangles).
pub fn crba(model: &Model, data: &mut Data, q: &[f64]) {
    debug_assert_eq!(q.len(), model.nq);
    composites(model, data, q);
    mass_matrix_from_composites(model, data);
}

/// Placements, world columns and world inertias at `q`, then the composites `Y_c,i` leaves first.
pub(crate) fn composites(model: &Model, data: &mut Data, q: &[f64]) {
    let n = model.njoints();
    for i in 1..n {
        let j = &model.joints[i];
        let li = j.kind.local_placement(&j.placement, &q[j.idx_q..]);
        data.li_m_i[i] = li;
        data.o_m_i[i] = if j.parent == 0 { li } else { data.o_m_i[j.parent].compose(&li) };
        data.o_ycrb[i] = Data::world_inertia(&mut data.rot_com, model, i, &data.o_m_i[i]);
        update_joint_subspace(model, data, i);
    }
    for i in (2..n).rev() {
        let p = model.joints[i].parent;
        if p != 0 {
            let y = data.o_ycrb[i];
            data.o_ycrb[p] += y;
        }
    }
}

/// `M[j, i] = ⁰S_jᵀ Y_c,i ⁰S_i` from the composites and world columns in `data`.
pub(crate) fn mass_matrix_from_composites(model: &Model, data: &mut Data) {
    let nv = model.nv;
    assert_eq!(data.mass_matrix.shape(), (nv, nv));
    let m = data.mass_matrix.as_mut_slice();
    let o_s = &data.o_s[..nv];
    for i in 1..model.njoints() {
        let j = &model.joints[i];
        let y = &data.o_ycrb[i];
        for c in j.idx_v..j.idx_v + j.nv() {
            let f = y.mul_motion(&o_s[c]);
            // Columns of this joint up to c, then every ancestor's (column-major: (r, c) at c nv + r).
            for r in j.idx_v..=c {
                let x = o_s[r].dot(&f);
                m[c * nv + r] = x;
                m[r * nv + c] = x;
            }
            let mut a = j.parent;
            while a != 0 {
                let ja = &model.joints[a];
                for r in ja.idx_v..ja.idx_v + ja.nv() {
                    let x = o_s[r].dot(&f);
                    m[c * nv + r] = x;
                    m[r * nv + c] = x;
                }
                a = ja.parent;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::rnea;
    use crate::testing::{random_state, random_tree, Rng, RngExt};

    #[test]
    fn mass_matrix_is_symmetric_positive_definite_and_matches_rnea() {
        for (seed, floating) in [(1, true), (2, false), (3, true)] {
            let model = random_tree(seed, 14, floating);
            let mut data = Data::new(&model);
            let mut rng = Rng::new(seed + 100);
            for _ in 0..20 {
                let (q, v) = random_state(&model, &mut rng);
                let a = rng.vec(model.nv, -3.0, 3.0);
                crba(&model, &mut data, &q);
                let m = data.mass_matrix.clone();
                assert!((&m - m.transpose()).norm() < 1e-12 * m.norm());
                assert!(m.clone().cholesky().is_some(), "M not positive definite");
                // M a = τ(q, v, a) − τ(q, v, 0).
                rnea(&model, &mut data, &q, &v, &a);
                let t1 = nalgebra::DVector::from_column_slice(&data.tau);
                rnea(&model, &mut data, &q, &v, &vec![0.0; model.nv]);
                let t0 = nalgebra::DVector::from_column_slice(&data.tau);
                let ma = &m * nalgebra::DVector::from_column_slice(&a);
                assert!((ma - (t1 - t0)).norm() < 1e-10 * (1.0 + m.norm()));
            }
        }
    }
}
