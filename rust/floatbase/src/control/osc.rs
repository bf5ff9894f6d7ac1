//! Operational space control (Khatib 1987) of one frame of any model.
//!
//! # The law, in floatbase's notation
//!
//! The lecture writes `B q̈ + C + g = τ`; here `M(q) v̇ + h(q, v) = τ` with `h = C(q, v) v + g(q)`
//! (`nonlinear_effects`) and `g = h(q, 0)`. The task is `m` rows of the frame's local-world-aligned
//! Jacobian: `ẋ = J v` with `J v = [ṗ; ω]` (frame-origin velocity, angular velocity, world axes), and
//! `ẍ = J v̇ + J̇ v`, `J̇ v` being `frame_jacobian_drift(.., LocalWorldAligned)`.
//!
//! Multiplying the dynamics by `J M⁻¹` and using `J v̇ = ẍ − J̇ v`:
//!
//! `ẍ − J̇ v + J M⁻¹ h = J M⁻¹ τ`.
//!
//! With `τ = Jᵀ F` this is the operational space dynamics (lecture: `B̄ ẍ + C̄ + ḡ = F`)
//!
//! `Λ ẍ + μ + p = F`,  `Λ = (J M⁻¹ Jᵀ)⁻¹`,  `μ = Λ (J M⁻¹ (h − g) − J̇ v)`,  `p = Λ J M⁻¹ g`,
//!
//! so `F = Λ ẍ_ref + μ + p` gives `ẍ = ẍ_ref`, with the PD reference
//! `ẍ_ref = ẍ_d + K_d (ẋ_d − ẋ) + K_p e`, `e = [p_d − p; log₃(R_d Rᵀ)]` (world axes, rows selected).
//! The lecture's `τ = B J̄ (ẍ_ref − J̇ q̇ + J B⁻¹ (C + g))` is the same torque, since `M J̄ = Jᵀ Λ`.
//!
//! Null space: with `J̄ = M⁻¹ Jᵀ Λ` (inertia-weighted pseudo-inverse, `J J̄ = I`),
//!
//! `τ = Jᵀ F + (I − Jᵀ J̄ᵀ) τ_null`,  and  `J M⁻¹ (I − Jᵀ J̄ᵀ) = J M⁻¹ − Λ⁻¹ Λ J M⁻¹ = 0`,
//!
//! so `τ_null` changes no task acceleration (the lecture's `(I − Jᵀ J̄)` needs the transpose on `J̄` to
//! be `nv × nv`). It is evaluated as `τ = τ_null + Jᵀ (F − J̄ᵀ τ_null)`.
//!
//! # Drive model
//!
//! Geared joints add rotor inertia and viscous friction: `(M + A) v̇ + h + D v = τ` with `A`, `D`
//! diagonal ([`OperationalSpace::armature`], [`OperationalSpace::damping`], zero by default). Set them
//! to the plant's (for `Sim`: `ActuatorOptions::armature`, `::damping` on the actuated coordinates), or
//! `Λ` is that of the bare links and the null space is not dynamically consistent for the real plant.
//!
//! # Floating base
//!
//! `τ` is a full `nv` generalized force. OSC as written needs every coordinate actuated: a fixed base.
//! On a floating base the first six entries (a base wrench) cannot be applied; use it for the actuated
//! part under a separate floating-base law (the inverse dynamics laws of this module).
//!
//! # Near singularities
//!
//! `J M⁻¹ Jᵀ` is factored with nalgebra's Cholesky. When its smallest pivot falls below
//! `singular_threshold · max diag` (or the factor fails) it is damped to `J M⁻¹ Jᵀ + δ I`, `δ` the
//! shortfall, so `Λ` stays bounded; then `J J̄ = I − δ Λ ≠ I` and [`OperationalSpace::regularization`]
//! reports `δ` (0 when undamped).
//!
//! Everything is preallocated in [`OperationalSpace::new`]; `update`, `reference` and `torque` allocate
//! nothing.

use crate::algorithms::{cholesky, compute_all_terms, frame_jacobian, frame_jacobian_drift, nonlinear_effects, ReferenceFrame};
use crate::model::{Data, Model, ModelError};
use crate::spatial::{Mat3, Vec3, Vec6, SE3};
use nalgebra::{Cholesky, DMatrix, DVector, DVectorView, Rotation3, UnitQuaternion};

/// Task rows of the 6-D `[ṗ; ω]` Jacobian: the frame origin's position.
pub const POSITION: [usize; 3] = [0, 1, 2];
/// The frame's orientation.
pub const ORIENTATION: [usize; 3] = [3, 4, 5];
/// Position and orientation.
pub const POSE: [usize; 6] = [0, 1, 2, 3, 4, 5];

/// `log₃(R)`: the rotation vector `θ a` with `R = exp([θ a]×)`, `θ ∈ [0, π]` (via the quaternion, so it
/// stays accurate near `θ = π`).
pub fn log3(r: &Mat3) -> Vec3 {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    let (mut w, mut v) = (q.w, q.imag());
    if w < 0.0 {
        w = -w;
        v = -v;
    }
    let s = v.norm();
    if s < 1e-12 {
        v * (2.0 / w)
    } else {
        v * (2.0 * s.atan2(w) / s)
    }
}

/// Desired motion of the task frame, world axes: `placement` (`p_d`, `R_d`), `velocity = [ṗ_d; ω_d]`,
/// `acceleration = [p̈_d; ω̇_d]`. Only the task's rows are read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskTarget {
    pub placement: SE3,
    pub velocity: Vec6,
    pub acceleration: Vec6,
}

impl TaskTarget {
    /// A position trajectory point (orientation identity, angular parts zero).
    pub fn position(p: Vec3, v: Vec3, a: Vec3) -> Self {
        let z = Vec3::zeros();
        TaskTarget { placement: SE3::from_translation(p), velocity: stack(&v, &z), acceleration: stack(&a, &z) }
    }
    /// A pose held at rest.
    pub fn at_rest(placement: SE3) -> Self {
        TaskTarget { placement, velocity: Vec6::zeros(), acceleration: Vec6::zeros() }
    }
}

/// Diagonal PD gains per 6-D row `[lin; ang]` (1/s², 1/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskGains {
    pub kp: Vec6,
    pub kd: Vec6,
}

impl TaskGains {
    pub fn new(kp_lin: f64, kd_lin: f64, kp_ang: f64, kd_ang: f64) -> Self {
        TaskGains { kp: stack(&Vec3::repeat(kp_lin), &Vec3::repeat(kp_ang)), kd: stack(&Vec3::repeat(kd_lin), &Vec3::repeat(kd_ang)) }
    }
    /// `K_p = ω²`, `K_d = 2ω`: the closed task loop `ë + K_d ė + K_p e = 0` critically damped.
    pub fn critically_damped(omega_lin: f64, omega_ang: f64) -> Self {
        Self::new(omega_lin * omega_lin, 2.0 * omega_lin, omega_ang * omega_ang, 2.0 * omega_ang)
    }
}

fn stack(a: &Vec3, b: &Vec3) -> Vec6 {
    Vec6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

/// Operational space controller of one frame: the task-space terms at `(q, v)` and the torque law.
/// Results are public fields, valid after [`update`](Self::update).
#[derive(Clone, Debug)]
pub struct OperationalSpace {
    /// The task frame.
    pub frame: usize,
    rows: Vec<usize>,
    /// Rotor inertia added to `diag(M)` (`nv`, kg·m²).
    pub armature: Vec<f64>,
    /// Viscous joint friction `D v` added to `h` (`nv`, N·m·s/rad).
    pub damping: Vec<f64>,
    /// Relative pivot of `J M⁻¹ Jᵀ` below which `Λ` is damped (default 1e-6).
    pub singular_threshold: f64,

    /// World placement of the frame at `q`.
    pub placement: SE3,
    /// Task velocity `ẋ = J v` (`m`).
    pub velocity: DVector<f64>,
    /// Task Jacobian `J` (`m × nv`, LWA rows).
    pub jacobian: DMatrix<f64>,
    /// `J̇ v` (`m`).
    pub drift: DVector<f64>,
    /// `M⁻¹ Jᵀ` (`nv × m`).
    pub minv_jt: DMatrix<f64>,
    /// `J M⁻¹ Jᵀ` (`m × m`, undamped).
    pub lambda_inv: DMatrix<f64>,
    /// `Λ` (`m × m`).
    pub lambda: DMatrix<f64>,
    /// `δ` added to `J M⁻¹ Jᵀ`'s diagonal this update (0 when not near singular).
    pub regularization: f64,
    /// `J̄ = M⁻¹ Jᵀ Λ` (`nv × m`).
    pub jbar: DMatrix<f64>,
    /// Coriolis/centrifugal `μ` and gravity `p` task forces (`m`).
    pub mu: DVector<f64>,
    pub p: DVector<f64>,
    /// `h(q, v) + D v` and `g(q)` (`nv`).
    pub h: DVector<f64>,
    pub g: DVector<f64>,
    /// The last reference `ẍ_ref`, task force `F` and torque `τ`.
    pub xdd_ref: DVector<f64>,
    pub force: DVector<f64>,
    pub tau: DVector<f64>,

    zeros: Vec<f64>,
    chol: DMatrix<f64>,
    tmp_m: DVector<f64>,
    tmp_nv: DVector<f64>,
}

impl OperationalSpace {
    /// A controller of frame `frame` over task rows `rows` (indices into `[ṗ; ω]`, e.g. [`POSITION`]).
    ///
    /// # Panics
    /// If `frame` is not a frame of `model`, or `rows` is empty, repeats a row or has one above 5.
    pub fn new(model: &Model, frame: usize, rows: &[usize]) -> Self {
        assert!(frame < model.frames.len(), "no frame {frame}");
        assert!(!rows.is_empty() && rows.iter().all(|&r| r < 6), "task rows must be in 0..6, got {rows:?}");
        assert!((0..rows.len()).all(|i| !rows[..i].contains(&rows[i])), "task rows repeat: {rows:?}");
        let (nv, m) = (model.nv, rows.len());
        OperationalSpace {
            frame,
            rows: rows.to_vec(),
            armature: vec![0.0; nv],
            damping: vec![0.0; nv],
            singular_threshold: 1e-6,
            placement: SE3::identity(),
            velocity: DVector::zeros(m),
            jacobian: DMatrix::zeros(m, nv),
            drift: DVector::zeros(m),
            minv_jt: DMatrix::zeros(nv, m),
            lambda_inv: DMatrix::zeros(m, m),
            lambda: DMatrix::zeros(m, m),
            regularization: 0.0,
            jbar: DMatrix::zeros(nv, m),
            mu: DVector::zeros(m),
            p: DVector::zeros(m),
            h: DVector::zeros(nv),
            g: DVector::zeros(nv),
            xdd_ref: DVector::zeros(m),
            force: DVector::zeros(m),
            tau: DVector::zeros(nv),
            zeros: vec![0.0; nv],
            chol: DMatrix::zeros(m, m),
            tmp_m: DVector::zeros(m),
            tmp_nv: DVector::zeros(nv),
        }
    }

    /// [`new`](Self::new) for a frame given by name.
    pub fn for_frame(model: &Model, frame: &str, rows: &[usize]) -> Result<Self, ModelError> {
        Ok(Self::new(model, model.frame_id(frame)?, rows))
    }

    /// Task dimension `m`.
    pub fn dim(&self) -> usize {
        self.rows.len()
    }
    /// The task rows of `[ṗ; ω]`.
    pub fn rows(&self) -> &[usize] {
        &self.rows
    }

    /// All task-space terms at `(q, v)`: `J`, `J̇ v`, `ẋ`, `M⁻¹ Jᵀ`, `Λ`, `J̄`, `μ`, `p`. Uses `data`
    /// for the rigid-body algorithms (leaves `data.mass_factor` = factor of `M + A`).
    pub fn update(&mut self, model: &Model, data: &mut Data, q: &[f64], v: &[f64]) {
        let nv = model.nv;
        assert!(q.len() == model.nq && v.len() == nv && self.tau.len() == nv, "q, v or the controller do not match the model");
        assert!(self.armature.len() == nv && self.damping.len() == nv, "armature and damping must have nv entries");
        // M + A (factored), h + D v, g.
        compute_all_terms(model, data, q, v);
        data.mass_factor.copy_from(&data.mass_matrix);
        for k in 0..nv {
            data.mass_factor[(k, k)] += self.armature[k];
            self.h[k] = data.tau[k] + self.damping[k] * v[k];
        }
        cholesky::factor(model, &mut data.mass_factor);
        nonlinear_effects(model, data, q, &self.zeros);
        self.g.as_mut_slice().copy_from_slice(&data.tau);

        // J, J̇ v, ẋ.
        frame_jacobian(model, data, q, self.frame, ReferenceFrame::LocalWorldAligned);
        self.placement = data.o_m_f[self.frame];
        for (i, &r) in self.rows.iter().enumerate() {
            for k in 0..nv {
                self.jacobian[(i, k)] = data.jacobian[(r, k)];
            }
        }
        let a = frame_jacobian_drift(model, data, q, v, self.frame, ReferenceFrame::LocalWorldAligned).to_vec6();
        for (i, &r) in self.rows.iter().enumerate() {
            self.drift[i] = a[r];
        }
        self.velocity.gemv(1.0, &self.jacobian, &DVectorView::from_slice(v, nv), 0.0);

        // M⁻¹ Jᵀ by the sparse factor, column by column; J M⁻¹ Jᵀ.
        let m = self.rows.len();
        for i in 0..m {
            let col = &mut self.minv_jt.as_mut_slice()[i * nv..(i + 1) * nv];
            for (k, c) in col.iter_mut().enumerate() {
                *c = self.jacobian[(i, k)];
            }
            cholesky::solve(model, data, col);
        }
        self.lambda_inv.gemm(1.0, &self.jacobian, &self.minv_jt, 0.0);
        self.factor_lambda();
        self.jbar.gemm(1.0, &self.minv_jt, &self.lambda, 0.0);

        // μ = Λ (J M⁻¹ (h − g) − J̇ v), p = Λ J M⁻¹ g, with J M⁻¹ b = (M⁻¹ Jᵀ)ᵀ b.
        self.tmp_nv.copy_from(&self.h);
        self.tmp_nv -= &self.g;
        self.tmp_m.copy_from(&self.drift);
        self.tmp_m.gemv_tr(1.0, &self.minv_jt, &self.tmp_nv, -1.0);
        self.mu.gemv(1.0, &self.lambda, &self.tmp_m, 0.0);
        self.tmp_m.gemv_tr(1.0, &self.minv_jt, &self.g, 0.0);
        self.p.gemv(1.0, &self.lambda, &self.tmp_m, 0.0);
    }

    /// `Λ = (J M⁻¹ Jᵀ + δ I)⁻¹`, `δ = 0` unless a Cholesky pivot is below `singular_threshold · max diag`.
    fn factor_lambda(&mut self) {
        let m = self.rows.len();
        let scale = (0..m).map(|i| self.lambda_inv[(i, i)]).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
        let floor = self.singular_threshold * scale;
        self.chol.copy_from(&self.lambda_inv);
        let mut ch = Cholesky::new_unchecked(std::mem::take(&mut self.chol));
        let pivot = (0..m).map(|i| ch.l_dirty()[(i, i)].powi(2)).fold(f64::INFINITY, |a, b| if b.is_finite() { a.min(b) } else { 0.0 });
        self.regularization = 0.0;
        if !(pivot >= floor) {
            // Lift the smallest pivot to about the floor: damped least squares in task space.
            self.regularization = floor - pivot.max(0.0);
            let mut buf = ch.unpack_dirty();
            buf.copy_from(&self.lambda_inv);
            for i in 0..m {
                buf[(i, i)] += self.regularization;
            }
            ch = Cholesky::new_unchecked(buf);
        }
        self.lambda.fill_with_identity();
        ch.solve_mut(&mut self.lambda);
        self.chol = ch.unpack_dirty();
    }

    /// `ẍ_ref = ẍ_d + K_d (ẋ_d − ẋ) + K_p e`, `e = [p_d − p; log₃(R_d Rᵀ)]`, task rows only, into
    /// `self.xdd_ref`.
    pub fn reference(&mut self, target: &TaskTarget, gains: &TaskGains) -> &DVector<f64> {
        let ep = target.placement.trans - self.placement.trans;
        let eo = if self.rows.iter().any(|&r| r >= 3) { log3(&(target.placement.rot * self.placement.rot.transpose())) } else { Vec3::zeros() };
        let e = stack(&ep, &eo);
        for (i, &r) in self.rows.iter().enumerate() {
            self.xdd_ref[i] = target.acceleration[r] + gains.kd[r] * (target.velocity[r] - self.velocity[i]) + gains.kp[r] * e[r];
        }
        &self.xdd_ref
    }

    /// `τ = Jᵀ (Λ ẍ_ref + μ + p) + (I − Jᵀ J̄ᵀ) τ_null` with `ẍ_ref = self.xdd_ref` (`nv` entries).
    pub fn torque(&mut self, tau_null: Option<&[f64]>) -> &[f64] {
        self.force.copy_from(&self.mu);
        self.force += &self.p;
        self.force.gemv(1.0, &self.lambda, &self.xdd_ref, 1.0);
        match tau_null {
            Some(t0) => {
                let t0 = DVectorView::from_slice(t0, self.tau.len());
                self.tau.copy_from(&t0);
                self.tmp_m.copy_from(&self.force);
                self.tmp_m.gemv_tr(-1.0, &self.jbar, &t0, 1.0);
                self.tau.gemv_tr(1.0, &self.jacobian, &self.tmp_m, 1.0);
            }
            None => self.tau.gemv_tr(1.0, &self.jacobian, &self.force, 0.0),
        }
        self.tau.as_slice()
    }

    /// [`torque`](Self::torque) for a given `ẍ_ref` (`m` entries).
    pub fn torque_for(&mut self, xdd_ref: &[f64], tau_null: Option<&[f64]>) -> &[f64] {
        self.xdd_ref.as_mut_slice().copy_from_slice(xdd_ref);
        self.torque(tau_null)
    }

    /// [`reference`](Self::reference) then [`torque`](Self::torque).
    pub fn control(&mut self, target: &TaskTarget, gains: &TaskGains, tau_null: Option<&[f64]>) -> &[f64] {
        self.reference(target, gains);
        self.torque(tau_null)
    }

    /// `out = (I − Jᵀ J̄ᵀ) tau`, the part of `tau` that does not accelerate the task.
    pub fn project_null(&self, tau: &[f64], out: &mut [f64]) {
        let nv = self.tau.len();
        out[..nv].copy_from_slice(&tau[..nv]);
        for i in 0..self.rows.len() {
            let s: f64 = (0..nv).map(|k| self.jbar[(k, i)] * tau[k]).sum();
            for k in 0..nv {
                out[k] -= self.jacobian[(i, k)] * s;
            }
        }
    }

    /// Task acceleration `ẍ = J v̇ + J̇ v` of a generalized acceleration `vdot` into `out` (`m`).
    pub fn task_acceleration(&self, vdot: &[f64], out: &mut [f64]) {
        for i in 0..self.rows.len() {
            out[i] = self.drift[i] + (0..vdot.len()).map(|k| self.jacobian[(i, k)] * vdot[k]).sum::<f64>();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::Ground;
    use crate::model::nao::NAO_URDF;
    use crate::sim::{Sim, SimOptions};

    fn fixed_nao() -> Model {
        Model::from_urdf_str(NAO_URDF, false).unwrap()
    }

    fn set(model: &Model, q: &mut [f64], name: &str, x: f64) {
        q[model.joints[model.joint_id(name).unwrap()].idx_q] = x;
    }

    #[test]
    fn explore() {
        let model = fixed_nao();
        let mut data = Data::new(&model);
        let f = model.frame_id("l_gripper").unwrap();
        for (a, b, c, d) in [(0.3, 0.3, -1.0, -1.0), (0.5, 0.2, -1.2, -1.1), (0.2, 0.4, -0.8, -0.9), (0.6, 0.3, -1.4, -1.2)] {
            let mut q = model.neutral();
            set(&model, &mut q, "LShoulderPitch", a);
            set(&model, &mut q, "LShoulderRoll", b);
            set(&model, &mut q, "LElbowYaw", c);
            set(&model, &mut q, "LElbowRoll", d);
            set(&model, &mut q, "LHand", 0.5);
            let mut osc = OperationalSpace::new(&model, f, &POSITION);
            osc.armature = vec![0.005; model.nv];
            osc.update(&model, &mut data, &q, &vec![0.0; model.nv]);
            let sv = osc.jacobian.clone().svd(false, false).singular_values;
            let ev = osc.lambda.clone().symmetric_eigenvalues();
            eprintln!("{a} {b} {c} {d}: p {:?} sv {:?} Λ eig {:?} reg {} g {:?}", osc.placement.trans.as_slice(), sv.as_slice(), ev.as_slice(), osc.regularization, osc.p.as_slice());
        }
        eprintln!("nv {} effort {:?}", model.nv, model.effort_limit);
        eprintln!("names {:?}", model.joint_names());
    }
}
