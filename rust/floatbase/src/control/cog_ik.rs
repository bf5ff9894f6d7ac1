//! COG inverse kinematics with the constraint-projected COG Jacobian (the lecture's "Theory of COG
//! inverse kinematics"), on the full floating-base velocity `v = [base; joints]`:
//!
//! - constraints `J_c v = c` (active soles: `c = 0`, no slipping; joint rows for a leg that follows its
//!   own trajectory: `c = θ̇_traj`; a foot following a pose trajectory: its twist), with `J_c⁺ = J_cᵀ (J_c J_cᵀ)⁻¹` and `N_c = I − J_c⁺ J_c`;
//! - `J_cog,const = J_cog N_c`, `ẋ_cog,ref = k_p (x_cog,des − x_cog) + ẋ_cog,des`;
//! - `v_des = J_c⁺ c + J_cog,const⁺ (ẋ_cog,ref − J_cog J_c⁺ c) + (N_c − J_cog,const⁺ J_cog,const) v_posture`,
//!   so `J_c v_des = c` and `J_cog v_des = ẋ_cog,ref` exactly, and a posture velocity (joints toward a
//!   nominal posture, trunk upright) acts in the null space left by both;
//! - `q_des(t + Δt) = q_des(t) ⊕ v_des Δt`, `q̈_des = (v_des(t) − v_des(t − Δt)) / Δt`, low-passed.

use crate::algorithms::{com_jacobian, integrate};
use crate::control::ContactSet;
use crate::model::{Data, Model};
use crate::spatial::Vec3;
use nalgebra::{Cholesky, DMatrix, DVector, Matrix3, UnitQuaternion};

/// Joint-velocity constraint rows: coordinate `dof` moves at `velocity`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointRow {
    pub dof: usize,
    pub velocity: f64,
}

/// A frame that follows a pose trajectory (a foot being put down): the rows of its local-world-aligned
/// Jacobian with target twist `[ṗ_d + k (p_d − p); ω_d + k log(R_d Rᵀ)]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameRow {
    pub frame: usize,
    pub position: Vec3,
    pub rotation: Matrix3<f64>,
    pub velocity: Vec3,
    pub angular_velocity: Vec3,
    pub gain: f64,
}

/// The COG IK state (desired configuration and velocity) and its gains.
#[derive(Clone, Debug)]
pub struct CogIk {
    /// COG feedback gain `k_p` (1/s).
    pub com_gain: f64,
    /// Posture velocity gain (1/s) toward `posture`.
    pub posture_gain: f64,
    /// Regularization of `J_cog,const J_cog,constᵀ` near singularities (m²/s²·s², tiny).
    pub damping: f64,
    /// Time constant (s) of the low-pass on `q̈_des`.
    pub accel_filter: f64,
    pub posture: Vec<f64>,
    pub q_des: Vec<f64>,
    pub v_des: DVector<f64>,
    pub a_des: DVector<f64>,
    data: Data,
    jc: DMatrix<f64>,
    started: bool,
}

impl CogIk {
    pub fn new(model: &Model, q0: &[f64]) -> CogIk {
        CogIk {
            com_gain: 20.0,
            posture_gain: 2.0,
            damping: 1e-8,
            accel_filter: 0.02,
            posture: q0.to_vec(),
            q_des: q0.to_vec(),
            v_des: DVector::zeros(model.nv),
            a_des: DVector::zeros(model.nv),
            data: Data::new(model),
            jc: DMatrix::zeros(0, model.nv),
            started: false,
        }
    }

    /// Restarts from configuration `q` at rest.
    pub fn reset(&mut self, q: &[f64]) {
        self.q_des.copy_from_slice(q);
        self.v_des.fill(0.0);
        self.a_des.fill(0.0);
        self.started = false;
    }

    /// The COG of the desired configuration.
    pub fn com(&mut self, model: &Model) -> Vec3 {
        crate::algorithms::center_of_mass(model, &mut self.data, &self.q_des)
    }

    /// The constraint rows of `contacts` and `joints` at the desired configuration, and their targets.
    /// (Reads the placements and world columns that `com_jacobian` left in `data` at `q_des`.)
    fn constraints(&mut self, model: &Model, contacts: &ContactSet, joints: &[JointRow], frames: &[FrameRow]) -> DVector<f64> {
        let mut feet = DMatrix::zeros(0, 0);
        contacts.jacobian_from_data(model, &mut self.data, &mut feet);
        let nf = feet.nrows();
        let k = nf + joints.len() + 6 * frames.len();
        if self.jc.nrows() != k {
            self.jc = DMatrix::zeros(k, model.nv);
        } else {
            self.jc.fill(0.0);
        }
        self.jc.view_mut((0, 0), (nf, model.nv)).copy_from(&feet);
        let mut c = DVector::zeros(k);
        for (i, row) in joints.iter().enumerate() {
            self.jc[(nf + i, row.dof)] = 1.0;
            c[nf + i] = row.velocity;
        }
        for (i, f) in frames.iter().enumerate() {
            let r = nf + joints.len() + 6 * i;
            let mut block = std::mem::take(&mut self.data.jacobian);
            crate::algorithms::get_frame_jacobian(model, &mut self.data, f.frame, crate::algorithms::ReferenceFrame::LocalWorldAligned, &mut block);
            self.jc.view_mut((r, 0), (6, model.nv)).copy_from(&block);
            self.data.jacobian = block;
            let pose = self.data.o_m_f[f.frame];
            let lin = f.velocity + (f.position - pose.trans) * f.gain;
            let rot_err = super::osc::log3(&(f.rotation * pose.rot.transpose()));
            let ang = f.angular_velocity + rot_err * f.gain;
            for a in 0..3 {
                c[r + a] = lin[a];
                c[r + 3 + a] = ang[a];
            }
        }
        c
    }

    /// One IK step of `dt` toward the COG target; returns `v_des`.
    pub fn step(&mut self, model: &Model, contacts: &ContactSet, joints: &[JointRow], frames: &[FrameRow], com: &Vec3, com_vel: &Vec3, dt: f64) -> &DVector<f64> {
        let nv = model.nv;
        com_jacobian(model, &mut self.data, &self.q_des);
        let jcog = self.data.com_jacobian.clone();
        let c = self.constraints(model, contacts, joints, frames);
        let x = self.data.com;
        let jc = &self.jc;
        // J_c⁺ y = J_cᵀ (J_c J_cᵀ)⁻¹ y.
        let a = Cholesky::new(jc * jc.transpose());
        let pinv_c = |y: &DVector<f64>| -> DVector<f64> {
            match &a {
                Some(ch) => jc.transpose() * ch.solve(y),
                None => DVector::zeros(nv),
            }
        };
        let v_c = if jc.nrows() > 0 { pinv_c(&c) } else { DVector::zeros(nv) };
        // J_cog,const = J_cog − (J_cog J_cᵀ) (J_c J_cᵀ)⁻¹ J_c.
        let jcc = match &a {
            Some(ch) if jc.nrows() > 0 => &jcog - (ch.solve(&(jc * jcog.transpose()))).transpose() * jc,
            _ => jcog.clone(),
        };
        let xd_ref = (com - x) * self.com_gain + com_vel;
        let b = Cholesky::new(&jcc * jcc.transpose() + Matrix3::identity() * self.damping);
        let pinv_cc = |y: &DVector<f64>| -> DVector<f64> {
            match &b {
                Some(ch) => jcc.transpose() * ch.solve(y),
                None => DVector::zeros(nv),
            }
        };
        let cog_err = DVector::from_column_slice((xd_ref - &jcog * &v_c).as_slice());
        let mut v = &v_c + pinv_cc(&cog_err);
        // Posture: joints toward the nominal posture, trunk toward its orientation, in the null space of both.
        let mut post = DVector::zeros(nv);
        let base = model.has_floating_base();
        let nb = if base { 6 } else { 0 };
        for jt in &model.joints[1..] {
            if jt.nv() == 1 && jt.nq() == 1 {
                post[jt.idx_v] = self.posture_gain * (self.posture[jt.idx_q] - self.q_des[jt.idx_q]);
            }
        }
        if base {
            let r = |q: &[f64]| UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[6], q[3], q[4], q[5]));
            let (rd, rp) = (r(&self.q_des), r(&self.posture));
            let w_world = (rp * rd.inverse()).scaled_axis();
            let w_local = rd.inverse() * w_world;
            for k in 0..3 {
                post[3 + k] = self.posture_gain * w_local[k];
            }
        }
        let _ = nb;
        let mut n_post = post.clone();
        if jc.nrows() > 0 {
            n_post -= pinv_c(&(jc * &post));
        }
        let jcc_post = &jcc * &n_post;
        n_post -= pinv_cc(&DVector::from_column_slice(jcc_post.as_slice()));
        v += n_post;
        // Integrate.
        let mut q_next = vec![0.0; model.nq];
        integrate(model, &self.q_des, v.as_slice(), dt, &mut q_next);
        self.q_des = q_next;
        // q̈_des by difference, low-passed (time constant `accel_filter`) so a change of the constraint set
        // (a foot released or restored) does not turn a step in v_des into an impulse.
        if self.started {
            let alpha = (dt / self.accel_filter.max(dt)).min(1.0);
            let raw = (&v - &self.v_des) / dt;
            self.a_des += (raw - &self.a_des) * alpha;
        } else {
            self.a_des.fill(0.0);
        }
        self.v_des = v;
        self.started = true;
        &self.v_des
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::nao::{nao, standing_configuration};

    #[test]
    fn ik_keeps_the_feet_still_and_moves_the_cog_as_asked() {
        let model = nao();
        let q0 = standing_configuration(&model);
        let mut ik = CogIk::new(&model, &q0);
        let feet = ContactSet::nao_feet(&model).unwrap();
        let start = ik.com(&model);
        let mut data = Data::new(&model);
        let mut jf = DMatrix::zeros(0, 0);
        for step in 0..2000 {
            let t = step as f64 * 1e-3;
            // A 3 cm sway to the left over 2 s (cosine), at constant height.
            let w = std::f64::consts::FRAC_PI_2;
            let target = start + Vec3::new(0.0, 0.015 * (1.0 - (w * t).cos()), 0.0);
            let vel = Vec3::new(0.0, 0.015 * w * (w * t).sin(), 0.0);
            let q_before = ik.q_des.clone();
            let v = ik.step(&model, &feet, &[], &[], &target, &vel, 1e-3).clone();
            feet.jacobian(&model, &mut data, &q_before, &mut jf);
            assert!((&jf * &v).amax() < 1e-10, "feet move: {}", (&jf * &v).amax());
            let err = (ik.com(&model) - target).norm();
            assert!(err < 1e-4, "COG error {err} at {t}");
        }
        let end = ik.com(&model);
        assert!((end - (start + Vec3::new(0.0, 0.03, 0.0))).norm() < 1e-4, "{:?}", end - start);
    }
}
