//! Centre of mass `c = Σ mᵢ cᵢ / Σ mᵢ` and its Jacobian `J_c = ∂c/∂q`.
//!
//! With the subtree mass `m_s` and first moment `h_s = m_s c_s` of joint `i`'s subtree (world frame), the
//! column of a coordinate with world motion column `[v; ω]` is `(m_s v + ω × h_s) / M`: the velocity
//! the coordinate gives the subtree's centre of mass, weighted by its share of the mass.

use super::jacobian::update_joint_subspace;
use super::kinematics::forward_kinematics;
use crate::model::{Data, Model};
use crate::spatial::Vec3;

/// World centre of mass at `q` (also into `data.com`).
pub fn center_of_mass(model: &Model, data: &mut Data, q: &[f64]) -> Vec3 {
    forward_kinematics(model, data, q);
    data.com = center_of_mass_from_placements(model, data);
    data.com
}

/// The centre of mass of `model`'s bodies at the world placements in `data.o_m_i` (of a model with the
/// same kinematics), as [`center_of_mass`] computes it.
pub(crate) fn center_of_mass_from_placements(model: &Model, data: &Data) -> Vec3 {
    let mut h = Vec3::zeros();
    let mut m = 0.0;
    for i in 1..model.njoints() {
        let y = &model.inertias[i];
        let o = &data.o_m_i[i];
        h += o.rot * y.h + o.trans * y.mass;
        m += y.mass;
    }
    if m > 0.0 {
        h / m
    } else {
        Vec3::zeros()
    }
}

/// Centre of mass (`data.com`) and its Jacobian (`data.com_jacobian`, 3 × nv) at `q`.
pub fn com_jacobian(model: &Model, data: &mut Data, q: &[f64]) {
    forward_kinematics(model, data, q);
    let n = model.njoints();
    // Subtree mass and first moment, accumulated leaves first (kept in o_ycrb's mass and h).
    for i in 1..n {
        let y = &model.inertias[i];
        let o = &data.o_m_i[i];
        data.o_ycrb[i].mass = y.mass;
        data.o_ycrb[i].h = o.rot * y.h + o.trans * y.mass;
        update_joint_subspace(model, data, i);
    }
    data.o_ycrb[0].mass = 0.0;
    data.o_ycrb[0].h = Vec3::zeros();
    for i in (1..n).rev() {
        let p = model.joints[i].parent;
        let (m, h) = (data.o_ycrb[i].mass, data.o_ycrb[i].h);
        data.o_ycrb[p].mass += m;
        data.o_ycrb[p].h += h;
    }
    let total = data.o_ycrb[0].mass;
    let inv = if total > 0.0 { 1.0 / total } else { 0.0 };
    data.com = data.o_ycrb[0].h * inv;
    for k in 0..model.nv {
        let i = model.dof_joint[k];
        let s = &data.o_s[k];
        let y = &data.o_ycrb[i];
        let col = (s.lin * y.mass + s.ang.cross(&y.h)) * inv;
        data.com_jacobian[(0, k)] = col.x;
        data.com_jacobian[(1, k)] = col.y;
        data.com_jacobian[(2, k)] = col.z;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::integrate;
    use crate::testing::{random_state, random_tree, Rng};
    use nalgebra::DVector;

    #[test]
    fn com_jacobian_times_velocity_is_com_velocity() {
        let model = random_tree(51, 14, true);
        let mut data = Data::new(&model);
        let mut rng = Rng::new(11);
        let eps = 1e-6;
        for _ in 0..20 {
            let (q, v) = random_state(&model, &mut rng);
            let mut qp = vec![0.0; model.nq];
            let mut qm = vec![0.0; model.nq];
            integrate(&model, &q, &v, eps, &mut qp);
            integrate(&model, &q, &v, -eps, &mut qm);
            let fd = (center_of_mass(&model, &mut data, &qp) - center_of_mass(&model, &mut data, &qm)) / (2.0 * eps);
            let c = center_of_mass(&model, &mut data, &q);
            com_jacobian(&model, &mut data, &q);
            assert!((data.com - c).norm() < 1e-14);
            let jv = &data.com_jacobian * DVector::from_column_slice(&v);
            assert!((jv - DVector::from_column_slice(fd.as_slice())).amax() < 1e-7);
        }
    }
}
