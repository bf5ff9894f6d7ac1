//! The balance controller (the lecture's NAO implementation): COG IK gives `q_des, v_des, q̈_des`, a joint
//! PD turns them into `q̈_ref = q̈_des + K_d (v_des − v) + K_p (q_des ⊖ q)`, projected to be consistent with
//! the active contacts, and the QR law turns `q̈_ref` into torques, at every servo tick. The base of the
//! IK state follows the measured base each tick, so the IK plans joint motion from where the robot is.

use super::cog_ik::{CogIk, JointRow};
use super::inverse_dynamics::{project_consistent, qr_law, IdSolution};
use super::ContactSet;
use crate::algorithms::{compute_all_terms, difference};
use crate::model::{Data, Model};
use crate::spatial::Vec3;
use nalgebra::{DMatrix, DVector};

/// Gains of the balance controller (accelerations in 1/s², 1/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BalanceGains {
    pub kp: f64,
    pub kd: f64,
    /// COG IK feedback gain (1/s).
    pub com_gain: f64,
    /// IK posture gain (1/s).
    pub posture_gain: f64,
    /// Rotor inertia the controller adds to `M`'s joint diagonal (its model of the drives).
    pub armature: f64,
}

impl Default for BalanceGains {
    fn default() -> Self {
        BalanceGains { kp: 400.0, kd: 40.0, com_gain: 10.0, posture_gain: 2.0, armature: 0.005 }
    }
}

/// What the task asks for at one tick.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct BalanceTargets {
    pub com: Vec3,
    pub com_vel: Vec3,
    /// Joints that follow their own trajectory (a lifted leg): coordinate, position, velocity.
    pub joints: Vec<(usize, f64, f64)>,
}

/// COG IK + joint PD + QR inverse dynamics.
#[derive(Clone, Debug)]
pub struct BalanceController {
    pub model: Model,
    pub gains: BalanceGains,
    pub contacts: ContactSet,
    pub ik: CogIk,
    data: Data,
    m: DMatrix<f64>,
    jc: DMatrix<f64>,
    drift: DVector<f64>,
    rows: Vec<JointRow>,
    pub last: IdSolution,
    pub qdd_ref: DVector<f64>,
}

impl BalanceController {
    /// A controller of `model` (its nominal model) with the soles as contacts, starting at `q0`.
    pub fn new(model: Model, contacts: ContactSet, q0: &[f64], gains: BalanceGains) -> BalanceController {
        let nv = model.nv;
        let mut ik = CogIk::new(&model, q0);
        ik.com_gain = gains.com_gain;
        ik.posture_gain = gains.posture_gain;
        BalanceController {
            data: Data::new(&model),
            m: DMatrix::zeros(nv, nv),
            jc: DMatrix::zeros(0, nv),
            drift: DVector::zeros(0),
            rows: Vec::new(),
            last: IdSolution { tau: DVector::zeros(nv - 6), lambda: DVector::zeros(0) },
            qdd_ref: DVector::zeros(nv),
            model,
            gains,
            contacts,
            ik,
        }
    }

    /// Restarts the IK at the measured configuration.
    pub fn reset(&mut self, q: &[f64]) {
        self.ik.reset(q);
        self.ik.posture.copy_from_slice(q);
    }

    /// Joint torques for the measured state `q, v` at one tick of `dt`.
    pub fn compute(&mut self, q: &[f64], v: &[f64], targets: &BalanceTargets, dt: f64) -> &IdSolution {
        let model = &self.model;
        let nv = model.nv;
        // The IK plans from the measured base.
        self.ik.q_des[..7].copy_from_slice(&q[..7]);
        self.rows.clear();
        for &(dof, pos, vel) in &targets.joints {
            let iq = model.joints[model.dof_joint[dof]].idx_q;
            // Track the trajectory, correcting the IK state's drift from it.
            self.rows.push(JointRow { dof, velocity: vel + self.gains.posture_gain * 10.0 * (pos - self.ik.q_des[iq]) });
        }
        self.ik.step(model, &self.contacts, &self.rows, &targets.com, &targets.com_vel, dt);
        // q̈_des = a_des + K_d (v_des − v) + K_p (q_des ⊖ q), then consistent with the contacts.
        let mut err = vec![0.0; nv];
        difference(model, q, &self.ik.q_des, &mut err);
        let mut qdd = self.ik.a_des.clone();
        for k in 0..nv {
            qdd[k] += self.gains.kd * (self.ik.v_des[k] - v[k]) + self.gains.kp * err[k];
        }
        compute_all_terms(model, &mut self.data, q, v);
        self.m.copy_from(&self.data.mass_matrix);
        for k in 6..nv {
            self.m[(k, k)] += self.gains.armature;
        }
        let h = DVector::from_column_slice(&self.data.tau);
        self.contacts.jacobian(model, &mut self.data, q, &mut self.jc);
        self.contacts.drift(model, &mut self.data, q, v, &mut self.drift);
        project_consistent(&self.jc, &self.drift, &mut qdd);
        self.last = qr_law(model, &self.m, &h, &self.jc, &qdd);
        self.qdd_ref = qdd;
        &self.last
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::nao::nao;
    use crate::sim::{Sim, SimOptions};

    fn standing() -> (Sim, BalanceController) {
        let mut sim = Sim::new(nao(), SimOptions::default()).unwrap();
        sim.reset_standing().unwrap();
        let model = sim.model.clone();
        let contacts = ContactSet::nao_feet(&model).unwrap();
        let ctrl = BalanceController::new(model, contacts, sim.q(), BalanceGains::default());
        (sim, ctrl)
    }

    #[test]
    fn the_cog_follows_a_sway_in_the_simulator() {
        let (mut sim, mut ctrl) = standing();
        let start = crate::algorithms::center_of_mass(&ctrl.model, &mut Data::new(&ctrl.model), sim.q());
        let mut worst: f64 = 0.0;
        let mut data = Data::new(&ctrl.model);
        let mut max_tau: f64 = 0.0;
        for step in 0..4000 {
            let t = step as f64 * 1e-3;
            let w = std::f64::consts::PI / 2.0;
            let targets = BalanceTargets {
                com: start + Vec3::new(0.0, 0.02 * (1.0 - (w * t).cos()), 0.0),
                com_vel: Vec3::new(0.0, 0.02 * w * (w * t).sin(), 0.0),
                joints: vec![],
            };
            let tau = ctrl.compute(sim.q(), sim.v(), &targets, 1e-3).tau.clone();
            max_tau = max_tau.max(tau.amax());
            sim.step(tau.as_slice()).unwrap();
            let c = crate::algorithms::center_of_mass(&ctrl.model, &mut data, sim.q());
            if step > 100 {
                worst = worst.max((c - targets.com).norm());
            }
        }
        eprintln!("COG tracking error {worst:.2e} m, max |tau| {max_tau:.2}");
        assert!(worst < 2e-3);
    }
}
