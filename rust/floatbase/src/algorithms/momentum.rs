//! Spatial momentum of the whole robot about the world origin, `h = Σᵢ ⁰Yᵢ ⁰vᵢ`, written `[p; L_O]`
//! (linear momentum, angular momentum about the origin), and the total inertia `Σᵢ ⁰Yᵢ` that maps a
//! rigid twist of the whole robot to momentum.

use super::jacobian::update_joint_subspace;
use super::kinematics::forward_kinematics;
use crate::model::{Data, Model};
use crate::spatial::{Force, Inertia, Motion};

/// World momentum at `q, v` (also leaves `data.ov`, `data.o_y`, `data.o_s` for that state).
pub fn world_momentum(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> (Force, Inertia) {
    forward_kinematics(model, data, q);
    let mut h = Force::zero();
    let mut total = Inertia::zero();
    for i in 1..model.njoints() {
        update_joint_subspace(model, data, i);
        let j = &model.joints[i];
        let mut vi = if j.parent == 0 { Motion::zero() } else { data.ov[j.parent] };
        for k in j.idx_v..j.idx_v + j.nv() {
            vi += data.o_s[k] * v[k];
        }
        data.ov[i] = vi;
        let y = Data::world_inertia(&mut data.rot_com, model, i, &data.o_m_i[i]);
        data.o_y[i] = y;
        h += y.mul_motion(&vi);
        total += y;
    }
    (h, total)
}

/// World momentum `h = Σₖ Y_c,j(k) ⁰Sₖ vₖ` from the composite inertias and world columns a [`crba`] pass
/// left in `data` (each coordinate moves its joint's whole subtree).
///
/// [`crba`]: super::crba
pub fn momentum_from_composites(model: &Model, data: &Data, v: &[f64]) -> Force {
    let mut h = Force::zero();
    for k in 0..model.nv {
        h += data.o_ycrb[model.dof_joint[k]].mul_motion(&(data.o_s[k] * v[k]));
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::crba;
    use crate::testing::{random_state, random_tree, Rng};
    use nalgebra::DVector;

    #[test]
    fn momentum_is_the_base_rows_of_m_v_written_in_the_world() {
        // For a free-flyer root, the first six rows of M v are the momentum in the base frame.
        let model = random_tree(71, 10, true);
        let mut data = Data::new(&model);
        let (q, v) = random_state(&model, &mut Rng::new(2));
        let (h, _) = world_momentum(&model, &mut data, &q, &v);
        let base = data.o_m_i[1];
        crba(&model, &mut data, &q);
        let hc = momentum_from_composites(&model, &data, &v);
        assert!((hc.to_vec6() - h.to_vec6()).amax() < 1e-12);
        let mv = &data.mass_matrix * DVector::from_column_slice(&v);
        let hb = base.act_inv_force(&h).to_vec6();
        for k in 0..6 {
            assert!((mv[k] - hb[k]).abs() < 1e-10, "{k}: {} vs {}", mv[k], hb[k]);
        }
    }
}
