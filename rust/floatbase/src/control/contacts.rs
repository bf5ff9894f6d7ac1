//! Contact frames (soles) whose 6 DoF are constrained while active, and their stacked Jacobian and drift.

use crate::algorithms::{compute_joint_jacobians, forward_kinematics_vel, get_frame_drift, get_frame_jacobian, ReferenceFrame};
use crate::model::{Data, Model, ModelError};
use nalgebra::{DMatrix, DVector};

/// Named frames, each constraining the 6 DoF of its body while its flag is on (a flat sole contact).
#[derive(Clone, Debug, PartialEq)]
pub struct ContactSet {
    pub names: Vec<String>,
    pub frames: Vec<usize>,
    pub active: Vec<bool>,
}

impl ContactSet {
    pub fn new(model: &Model, names: &[&str]) -> Result<ContactSet, ModelError> {
        let frames = names.iter().map(|n| model.frame_id(n)).collect::<Result<Vec<_>, _>>()?;
        Ok(ContactSet { names: names.iter().map(|s| s.to_string()).collect(), frames, active: vec![true; names.len()] })
    }
    /// The NAO's soles, both active.
    pub fn nao_feet(model: &Model) -> Result<ContactSet, ModelError> {
        ContactSet::new(model, &["l_sole", "r_sole"])
    }
    pub fn set_active(&mut self, name: &str, on: bool) -> Result<(), ModelError> {
        let k = self.names.iter().position(|n| n == name).ok_or_else(|| ModelError::UnknownFrame(name.into()))?;
        self.active[k] = on;
        Ok(())
    }
    /// Number of constraint rows, `k = 6 · active`.
    pub fn rows(&self) -> usize {
        6 * self.active.iter().filter(|a| **a).count()
    }
    /// `J_c` (`k × nv`, local-world-aligned: `[ṗ; ω]` of each active sole) at `q` into `jc`.
    pub fn jacobian(&self, model: &Model, data: &mut Data, q: &[f64], jc: &mut DMatrix<f64>) {
        compute_joint_jacobians(model, data, q);
        self.jacobian_from_data(model, data, jc);
    }

    /// `J_c` from the placements and world columns already in `data` (after `compute_all_terms`,
    /// `crba`, `com_jacobian` or `compute_joint_jacobians` at the configuration wanted).
    pub fn jacobian_from_data(&self, model: &Model, data: &mut Data, jc: &mut DMatrix<f64>) {
        let k = self.rows();
        if jc.shape() != (k, model.nv) {
            *jc = DMatrix::zeros(k, model.nv);
        }
        let mut r = 0;
        for (&f, _) in self.frames.iter().zip(&self.active).filter(|(_, a)| **a) {
            let mut block = std::mem::take(&mut data.jacobian);
            get_frame_jacobian(model, data, f, ReferenceFrame::LocalWorldAligned, &mut block);
            jc.view_mut((r, 0), (6, model.nv)).copy_from(&block);
            data.jacobian = block;
            r += 6;
        }
    }

    /// `J_c` into `jc` (already `k × nv`) from the placements and world columns in `data`, written in
    /// place (the same values as [`ContactSet::jacobian_from_data`]).
    pub(crate) fn jacobian_in_place(&self, model: &Model, data: &mut Data, jc: &mut DMatrix<f64>) {
        debug_assert_eq!(jc.shape(), (self.rows(), model.nv));
        jc.as_mut_slice().fill(0.0);
        let mut r = 0;
        for (&f, _) in self.frames.iter().zip(&self.active).filter(|(_, a)| **a) {
            crate::algorithms::jacobian::frame_jacobian_into_rows(model, data, f, ReferenceFrame::LocalWorldAligned, jc, r);
            r += 6;
        }
    }

    /// `J̇_c v` into `out` (already `k` long) from the twists and drift accelerations a
    /// `compute_all_terms_with_drift` pass left in `data` (the same values as [`ContactSet::drift`]).
    pub(crate) fn drift_from_data(&self, model: &Model, data: &mut Data, out: &mut DVector<f64>) {
        let mut r = 0;
        for (&f, _) in self.frames.iter().zip(&self.active).filter(|(_, a)| **a) {
            let a = crate::algorithms::jacobian::frame_drift_from(model, data, f, ReferenceFrame::LocalWorldAligned, true).to_vec6();
            out.rows_mut(r, 6).copy_from(&a);
            r += 6;
        }
    }

    /// `J̇_c v` (`k`): the classical accelerations of the active soles at `q̈ = 0`, one kinematics pass.
    pub fn drift(&self, model: &Model, data: &mut Data, q: &[f64], v: &[f64], out: &mut DVector<f64>) {
        let k = self.rows();
        if out.len() != k {
            *out = DVector::zeros(k);
        }
        let mut zeros = std::mem::take(&mut data.ddq);
        zeros.iter_mut().for_each(|x| *x = 0.0);
        forward_kinematics_vel(model, data, q, v, &zeros);
        data.ddq = zeros;
        let mut r = 0;
        for (&f, _) in self.frames.iter().zip(&self.active).filter(|(_, a)| **a) {
            let a = get_frame_drift(model, data, f, ReferenceFrame::LocalWorldAligned).to_vec6();
            out.rows_mut(r, 6).copy_from(&a);
            r += 6;
        }
    }
}
