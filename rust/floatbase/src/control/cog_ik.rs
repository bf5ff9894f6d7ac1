//! COG inverse kinematics with the constraint-projected COG Jacobian (the lecture's "Theory of COG
//! inverse kinematics"), on the full floating-base velocity `v = [base; joints]`:
//!
//! - constraints `J_c v = c` (active soles: `c = 0`, no slipping; joint rows for a leg that follows its
//!   own trajectory: `c = θ̇_traj`; a foot following a pose trajectory: its twist; the model's joint
//!   couplings, one motor for two joints: `v_s − m v_p = 0`), with `J_c⁺ = J_cᵀ (J_c J_cᵀ)⁻¹` and `N_c = I − J_c⁺ J_c`;
//! - `J_cog,const = J_cog N_c`, `ẋ_cog,ref = k_p (x_cog,des − x_cog) + ẋ_cog,des`;
//! - `v_des = J_c⁺ c + J_cog,const⁺ (ẋ_cog,ref − J_cog J_c⁺ c) + (N_c − J_cog,const⁺ J_cog,const) v_posture`,
//!   so `J_c v_des = c` and `J_cog v_des = ẋ_cog,ref` exactly, and a posture velocity (joints toward a
//!   nominal posture, trunk upright) acts in the null space left by both;
//! - `q_des(t + Δt) = q_des(t) ⊕ v_des Δt`, `q̈_des = (v_des(t) − v_des(t − Δt)) / Δt`, low-passed.

use crate::algorithms::{com_jacobian, integrate};
use crate::control::ContactSet;
use crate::model::{Data, Model};
use crate::spatial::Vec3;
use super::workspace::{cholesky_in_place, cholesky_solve, cholesky_solve_vec, gemv_into, gram_fma, mul_small, transpose_into, Mat, Vector};
use nalgebra::{DMatrix, DVector, Matrix3, UnitQuaternion};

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
    jc: Mat,
    started: bool,
    ws: Workspace,
}

/// The IK's scratch space (no allocation once each constraint count has been seen).
#[derive(Clone, Debug, Default)]
struct Workspace {
    jcog: DMatrix<f64>,
    jcog_t: DMatrix<f64>,
    c: Vector,
    jc_t: Mat,
    gram: Mat,
    y: Vector,
    jc_jcog_t: Mat,
    solved_t: Mat,
    jcc: DMatrix<f64>,
    jcc_t: DMatrix<f64>,
    gram3: DMatrix<f64>,
    v_c: DVector<f64>,
    y3: DVector<f64>,
    v: DVector<f64>,
    post: DVector<f64>,
    n_post: DVector<f64>,
    tmp: DVector<f64>,
    q_next: Vec<f64>,
}

impl Workspace {
    fn new(nq: usize, nv: usize) -> Workspace {
        Workspace {
            jcog: DMatrix::zeros(3, nv),
            jcog_t: DMatrix::zeros(nv, 3),
            jcc: DMatrix::zeros(3, nv),
            jcc_t: DMatrix::zeros(nv, 3),
            gram3: DMatrix::zeros(3, 3),
            v_c: DVector::zeros(nv),
            y3: DVector::zeros(3),
            v: DVector::zeros(nv),
            post: DVector::zeros(nv),
            n_post: DVector::zeros(nv),
            tmp: DVector::zeros(nv),
            q_next: vec![0.0; nq],
            ..Default::default()
        }
    }
}

/// `out ← J⁺ y = Jᵀ (J Jᵀ)⁻¹ y` given `Jᵀ` and the Cholesky factor of `J Jᵀ` (zeros without a factor).
fn pinv_apply(jt: &DMatrix<f64>, factor: Option<&DMatrix<f64>>, y: &mut DVector<f64>, out: &mut DVector<f64>) {
    match factor {
        Some(l) => {
            cholesky_solve_vec(l, y);
            gemv_into(out.as_mut_slice(), jt, y.as_slice());
        }
        None => out.fill(0.0),
    }
}

impl CogIk {
    /// The defaults of `damping` and `accel_filter`.
    pub(crate) fn new_settings() -> (f64, f64) {
        (1e-8, 0.02)
    }

    pub fn new(model: &Model, q0: &[f64]) -> CogIk {
        let (damping, accel_filter) = Self::new_settings();
        CogIk {
            com_gain: 20.0,
            posture_gain: 2.0,
            damping,
            accel_filter,
            posture: q0.to_vec(),
            q_des: q0.to_vec(),
            v_des: DVector::zeros(model.nv),
            a_des: DVector::zeros(model.nv),
            data: Data::new(model),
            jc: Mat::default(),
            started: false,
            ws: Workspace::new(model.nq, model.nv),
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

    /// The constraint rows of `contacts` and `joints` at the desired configuration into `self.jc`, and
    /// their targets into `self.ws.c`. (Reads the placements and world columns that `com_jacobian` left
    /// in `data` at `q_des`.)
    fn constraints(&mut self, model: &Model, contacts: &ContactSet, joints: &[JointRow], frames: &[FrameRow]) {
        let nf = contacts.rows();
        let couplings = &model.declarations.couplings;
        let k = nf + joints.len() + 6 * frames.len() + couplings.len();
        let jc = self.jc.shaped(k, model.nv);
        jc.as_mut_slice().fill(0.0);
        let mut r = 0;
        for (&f, _) in contacts.frames.iter().zip(&contacts.active).filter(|(_, a)| **a) {
            crate::algorithms::jacobian::frame_jacobian_into_rows(model, &mut self.data, f, crate::algorithms::ReferenceFrame::LocalWorldAligned, jc, r);
            r += 6;
        }
        let c = self.ws.c.sized(k);
        c.as_mut_slice().fill(0.0);
        for (i, row) in joints.iter().enumerate() {
            jc[(nf + i, row.dof)] = 1.0;
            c[nf + i] = row.velocity;
        }
        for (i, f) in frames.iter().enumerate() {
            let r = nf + joints.len() + 6 * i;
            crate::algorithms::jacobian::frame_jacobian_into_rows(model, &mut self.data, f.frame, crate::algorithms::ReferenceFrame::LocalWorldAligned, jc, r);
            let pose = self.data.o_m_f[f.frame];
            let lin = f.velocity + (f.position - pose.trans) * f.gain;
            let rot_err = super::osc::log3(&(f.rotation * pose.rot.transpose()));
            let ang = f.angular_velocity + rot_err * f.gain;
            for a in 0..3 {
                c[r + a] = lin[a];
                c[r + 3 + a] = ang[a];
            }
        }
        // The couplings: `q_des` starts coupled and `v_des` keeps it so (`c = 0`).
        let r0 = nf + joints.len() + 6 * frames.len();
        for (i, cp) in couplings.iter().enumerate() {
            let (p, s) = cp.dofs(model);
            jc[(r0 + i, s)] = 1.0;
            jc[(r0 + i, p)] = -cp.multiplier;
        }
    }

    /// One IK step of `dt` toward the COG target; returns `v_des`. Allocates nothing once each
    /// constraint count has been seen.
    #[allow(clippy::too_many_arguments)]
    pub fn step(&mut self, model: &Model, contacts: &ContactSet, joints: &[JointRow], frames: &[FrameRow], com: &Vec3, com_vel: &Vec3, dt: f64) -> &DVector<f64> {
        let nv = model.nv;
        com_jacobian(model, &mut self.data, &self.q_des);
        self.ws.jcog.as_mut_slice().copy_from_slice(self.data.com_jacobian.as_slice());
        self.constraints(model, contacts, joints, frames);
        let x = self.data.com;
        let ws = &mut self.ws;
        let jc = &self.jc.m;
        let k = jc.nrows();
        // J_c⁺ y = J_cᵀ (J_c J_cᵀ)⁻¹ y.
        let jc_t = ws.jc_t.shaped(nv, k);
        transpose_into(jc, jc_t);
        let gram = ws.gram.shaped(k, k);
        gram_fma(jc, gram);
        let a = cholesky_in_place(gram);
        let fa = if a { Some(&*gram) } else { None };
        if k > 0 {
            let y = ws.y.sized(k);
            y.copy_from(&ws.c.v);
            pinv_apply(jc_t, fa, y, &mut ws.v_c);
        } else {
            ws.v_c.as_mut_slice().fill(0.0);
        }
        // J_cog,const = J_cog − (J_cog J_cᵀ) (J_c J_cᵀ)⁻¹ J_c.
        if a && k > 0 {
            transpose_into(&ws.jcog, &mut ws.jcog_t);
            let t = ws.jc_jcog_t.shaped(k, 3);
            mul_small(jc, &ws.jcog_t, t);
            cholesky_solve(gram, t);
            let tt = ws.solved_t.shaped(3, k);
            transpose_into(t, tt);
            mul_small(tt, jc, &mut ws.jcc);
            for (o, g) in ws.jcc.as_mut_slice().iter_mut().zip(ws.jcog.as_slice()) {
                *o = g - *o;
            }
        } else {
            ws.jcc.copy_from(&ws.jcog);
        }
        let xd_ref = (com - x) * self.com_gain + com_vel;
        transpose_into(&ws.jcc, &mut ws.jcc_t);
        mul_small(&ws.jcc, &ws.jcc_t, &mut ws.gram3);
        for c in 0..3 {
            for r in 0..3 {
                ws.gram3[(r, c)] += if r == c { self.damping } else { 0.0 * self.damping };
            }
        }
        let b = cholesky_in_place(&mut ws.gram3);
        let fb = if b { Some(&ws.gram3) } else { None };
        // cog_err = ẋ_cog,ref − J_cog v_c.
        gemv_into(ws.y3.as_mut_slice(), &ws.jcog, ws.v_c.as_slice());
        for i in 0..3 {
            ws.y3[i] = xd_ref[i] - ws.y3[i];
        }
        pinv_apply(&ws.jcc_t, fb, &mut ws.y3, &mut ws.tmp);
        for i in 0..nv {
            ws.v[i] = ws.v_c[i] + ws.tmp[i];
        }
        // Posture: joints toward the nominal posture, trunk toward its orientation, in the null space of both.
        let post = &mut ws.post;
        post.as_mut_slice().fill(0.0);
        let base = model.has_floating_base();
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
        ws.n_post.copy_from(&ws.post);
        if k > 0 {
            let y = ws.y.sized(k);
            gemv_into(y.as_mut_slice(), jc, ws.post.as_slice());
            pinv_apply(jc_t, fa, y, &mut ws.tmp);
            ws.n_post -= &ws.tmp;
        }
        gemv_into(ws.y3.as_mut_slice(), &ws.jcc, ws.n_post.as_slice());
        pinv_apply(&ws.jcc_t, fb, &mut ws.y3, &mut ws.tmp);
        ws.n_post -= &ws.tmp;
        ws.v += &ws.n_post;
        let v = std::mem::take(&mut ws.v);
        self.advance(model, v.as_slice(), dt);
        self.ws.v = v;
        &self.v_des
    }

    /// The end of a step, once its velocity `v` (`nv`) is known: `q_des` integrated along it, `v_des = v`,
    /// and `q̈_des` by difference, low-passed (time constant `accel_filter`) so a change of the constraint
    /// set (a foot released or restored) does not turn a step in `v_des` into an impulse. What
    /// [`crate::control::ik_tape::IkTape`] replays a recorded step through, so a replayed step is a live
    /// one bit for bit.
    pub(crate) fn advance(&mut self, model: &Model, v: &[f64], dt: f64) {
        integrate(model, &self.q_des, v, dt, &mut self.ws.q_next);
        std::mem::swap(&mut self.q_des, &mut self.ws.q_next);
        if self.started {
            let alpha = (dt / self.accel_filter.max(dt)).min(1.0);
            for (i, &vi) in v.iter().enumerate() {
                let raw = (vi - self.v_des[i]) / dt;
                self.a_des[i] += (raw - self.a_des[i]) * alpha;
            }
        } else {
            self.a_des.fill(0.0);
        }
        self.v_des.as_mut_slice().copy_from_slice(v);
        self.started = true;
    }

    /// Whether the IK has taken a step since its last reset.
    pub(crate) fn started(&self) -> bool {
        self.started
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
