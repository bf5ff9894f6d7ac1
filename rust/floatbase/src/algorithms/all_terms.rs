//! The terms of the equation of motion `M(q) q̈ + h(q, v) = τ` at once (Pinocchio's `computeAllTerms`):
//! one kinematics pass feeds the world-frame CRBA and the local-frame RNEA with `a = 0`.

use super::crba::mass_matrix_from_composites;
use super::rnea::newton_euler_from_placements;
use crate::model::{Data, Model};

/// `data.mass_matrix = M(q)`, `data.tau = h(q, v)`, with `data.li_m_i`, `data.o_m_i`, the world columns
/// `data.o_s` and the composite inertias `data.o_ycrb` of `q`.
pub fn compute_all_terms(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) {
    debug_assert!(q.len() == model.nq && v.len() == model.nv);
    super::crba::composites(model, data, q);
    newton_euler_from_placements(model, data, v, None);
    mass_matrix_from_composites(model, data);
}

/// [`compute_all_terms`] that also leaves in `data.a_drift` the accelerations without gravity at `q̈ = 0`
/// (Pinocchio keeps `a` and `a_gf`): the contact drifts then need no second kinematics pass.
pub fn compute_all_terms_with_drift(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) {
    debug_assert!(q.len() == model.nq && v.len() == model.nv);
    super::crba::composites(model, data, q);
    super::rnea::newton_euler_with_drift(model, data, v);
    mass_matrix_from_composites(model, data);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::{crba, nonlinear_effects};
    use crate::testing::{random_state, random_tree, Rng};

    #[test]
    fn all_terms_equal_crba_and_nonlinear_effects() {
        let model = random_tree(81, 12, true);
        let mut data = Data::new(&model);
        let (q, v) = random_state(&model, &mut Rng::new(8));
        compute_all_terms(&model, &mut data, &q, &v);
        let (m, h) = (data.mass_matrix.clone(), data.tau.clone());
        crba(&model, &mut data, &q);
        nonlinear_effects(&model, &mut data, &q, &v);
        assert_eq!(m, data.mass_matrix);
        assert_eq!(h, data.tau);
    }
}
