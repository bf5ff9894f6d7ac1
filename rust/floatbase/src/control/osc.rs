//! Operational space control (Khatib 1987) of one frame of any model.
//!
//! # The law, in floatbase's notation
//!
//! The lecture writes `B q̈ + C + g = τ`; here `M(q) v̇ + h(q, v) = τ` with `h = C(q, v) v + g(q)`
//! (`compute_all_terms`) and `g = h(q, 0)` (from the CRBA's composite inertias, no second RNEA).
//! The task is `m` rows of the frame's local-world-aligned Jacobian: `J v = [ṗ; ω]` (frame-origin
//! velocity and angular velocity, world axes), `ẍ = J v̇ + J̇ v` with `J̇ v` from
//! `frame_jacobian_drift(.., LocalWorldAligned)`.
//!
//! Multiplying the dynamics by `J M⁻¹` and using `J v̇ = ẍ − J̇ v`:
//!
//! `ẍ − J̇ v + J M⁻¹ h = J M⁻¹ τ`.
//!
//! With `τ = Jᵀ F` this is the operational space dynamics (the lecture's `B̄ ẍ + C̄ + ḡ = F`, its
//! `B̄`, `C̄`, `ḡ` being our `Λ`, `μ`, `p`)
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
//! diagonal ([`OperationalSpace::armature`], [`OperationalSpace::damping`], zero by default); `M` and
//! `h` above then stand for `M + A` and `h + D v`. Set them to the plant's (for `Sim`:
//! `ActuatorOptions::armature` and `::damping` on the actuated coordinates), or `Λ` is that of the
//! bare links and the null space is not dynamically consistent for the real plant. Coulomb friction
//! is not modelled; the PD absorbs it.
//!
//! # Coupled joints: an actuation matrix `B`
//!
//! A model may declare couplings `q_s = m q_p + o` (one motor driving two joints, as the NAO's hip
//! yaw-pitch). Its velocities are `v = G ν` (`ν` the independent coordinates), or equivalently `C v = 0`
//! with one row `C = e_sᵀ − m e_pᵀ` per coupling, and the motors' command `u` enters as `τ = B u` with
//! `Gᵀ B = I` (fixed base: `u` has one entry per independent coordinate). The coupled dynamics are
//! `M v̇ + h = τ + Cᵀ λ_c`, `C v̇ = 0`, whose solution is `v̇ = M_c⁻¹ (τ − h)` with the constrained inverse
//! inertia
//!
//! `M_c⁻¹ = M⁻¹ − M⁻¹ Cᵀ (C M⁻¹ Cᵀ)⁻¹ C M⁻¹`  (`M_c⁻¹ Cᵀ = 0`: a force along `Cᵀ` moves nothing).
//!
//! Everything above holds with `M⁻¹` replaced by `M_c⁻¹` (`Λ = (J M_c⁻¹ Jᵀ)⁻¹`, `J̄ = M_c⁻¹ Jᵀ Λ`, `μ` and
//! `p` through `J M_c⁻¹`, and `J M_c⁻¹ (I − Jᵀ J̄ᵀ) = 0`), so the law's `τ` gives `ẍ = ẍ_ref` on the
//! coupled robot. Since `M_c⁻¹` sees only `Gᵀ τ` (`τ = G⁻ᵀ… + Cᵀ λ` splits `ℝⁿᵛ` as `range(B) ⊕ range(Cᵀ)`,
//! `Gᵀ Cᵀ = 0`), the motors apply it as `u = Gᵀ τ` ([`OperationalSpace::motor_torques`],
//! `control::actuation::Reduction::reduce_force`): `B Gᵀ τ − τ` lies in `range(Cᵀ)`, which the coupling
//! absorbs. The update computes `M_c⁻¹ Jᵀ` from `M⁻¹ Jᵀ` with `A = M⁻¹ Cᵀ` and `S = C A`:
//! `M_c⁻¹ Jᵀ = M⁻¹ Jᵀ − A S⁻¹ (C M⁻¹ Jᵀ)`.
//!
//! # Floating base
//!
//! `τ` is a full `nv` generalized force. OSC as written needs every coordinate actuated: a fixed base.
//! On a floating base the first six entries (a base wrench) cannot be applied: use OSC there for the
//! actuated part under a separate floating-base law (the floating-base inverse dynamics of `control`).
//!
//! # Near singularities
//!
//! `J M⁻¹ Jᵀ` is factored with nalgebra's Cholesky. When its smallest pivot falls below
//! `singular_threshold · max diag` (or the factor fails) it is damped to `J M⁻¹ Jᵀ + δ I`, `δ` the
//! shortfall, so `Λ` stays bounded; then `J J̄ = I − δ Λ ≠ I` and [`OperationalSpace::regularization`]
//! reports `δ` (0 when undamped).
//!
//! # Gravity in the null space
//!
//! `Jᵀ p` compensates only the task's share of gravity; with `τ_null = 0` the rest of the robot falls
//! in the null space. `τ_null = g + …` compensates all of it, since `Jᵀ p + (I − Jᵀ J̄ᵀ) g = g`
//! ([`OperationalSpace::g`] is `g(q)` of the last update).
//!
//! Everything is preallocated in [`OperationalSpace::new`]; `update`, `reference` and `torque` allocate
//! nothing.

use super::actuation::Reduction;
use crate::algorithms::{cholesky, compute_all_terms, frame_jacobian, frame_jacobian_drift, ReferenceFrame};
use crate::model::{Data, Model, ModelError};
use crate::spatial::{Mat3, Motion, Vec3, Vec6, SE3};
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
    frame: usize,
    rows: Vec<usize>,
    /// Velocity coordinates of the frame's joint chain: the only nonzero columns of `J`.
    support: Vec<usize>,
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
    /// `h(q, v) + D v` (the bias the law cancels) and `g(q)` (`nv`).
    pub h: DVector<f64>,
    pub g: DVector<f64>,
    /// The last reference `ẍ_ref`, task force `F` and torque `τ`.
    pub xdd_ref: DVector<f64>,
    pub force: DVector<f64>,
    pub tau: DVector<f64>,

    chol: DMatrix<f64>,
    tmp_m: DVector<f64>,
    tmp_nv: DVector<f64>,
    /// The couplings `(primary, secondary, multiplier)` as velocity coordinates, `A = M⁻¹ Cᵀ` (`nv × nc`),
    /// `S = C A` (`nc × nc`, factored in place) and a buffer of `nc`.
    couplings: Vec<(usize, usize, f64)>,
    reduction: Reduction,
    a_c: DMatrix<f64>,
    s_c: DMatrix<f64>,
    tmp_c: DVector<f64>,
}

impl OperationalSpace {
    /// A controller of frame `frame` over task rows `rows` (indices into `[ṗ; ω]`, e.g. [`POSITION`]).
    ///
    /// # Panics
    /// If `frame` is not a frame of `model` or is fixed to the world, or `rows` is empty, repeats a row
    /// or has one above 5.
    pub fn new(model: &Model, frame: usize, rows: &[usize]) -> Self {
        assert!(frame < model.frames.len(), "no frame {frame}");
        assert!(!rows.is_empty() && rows.iter().all(|&r| r < 6), "task rows must be in 0..6, got {rows:?}");
        assert!((0..rows.len()).all(|i| !rows[..i].contains(&rows[i])), "task rows repeat: {rows:?}");
        let (nv, m) = (model.nv, rows.len());
        let mut support = Vec::new();
        let mut i = model.frames[frame].parent_joint;
        while i != 0 {
            let j = &model.joints[i];
            support.extend(j.idx_v..j.idx_v + j.nv());
            i = j.parent;
        }
        support.sort_unstable();
        assert!(!support.is_empty(), "frame {frame} is fixed to the world: no task to control");
        let couplings: Vec<(usize, usize, f64)> = model.declarations.couplings.iter().map(|c| {
            let (p, s) = c.dofs(model);
            (p, s, c.multiplier)
        }).collect();
        let nc = couplings.len();
        OperationalSpace {
            frame,
            rows: rows.to_vec(),
            support,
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
            chol: DMatrix::zeros(m, m),
            tmp_m: DVector::zeros(m),
            tmp_nv: DVector::zeros(nv),
            couplings,
            reduction: Reduction::new(model),
            a_c: DMatrix::zeros(nv, nc),
            s_c: DMatrix::zeros(nc, nc),
            tmp_c: DVector::zeros(nc),
        }
    }

    /// [`new`](Self::new) for a frame given by name.
    pub fn for_frame(model: &Model, frame: &str, rows: &[usize]) -> Result<Self, ModelError> {
        Ok(Self::new(model, model.frame_id(frame)?, rows))
    }

    /// The task frame.
    pub fn frame(&self) -> usize {
        self.frame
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
        for (k, a) in self.armature.iter().enumerate() {
            data.mass_factor[(k, k)] += a;
            self.h[k] = data.tau[k] + self.damping[k] * v[k];
        }
        cholesky::factor(model, &mut data.mass_factor);
        // g(q) from the composites the CRBA left: at v = 0, q̈ = 0 every body accelerates by −g₀ in the
        // world, so the force across coordinate k is Y_c ⁰a with ⁰a = [−g₀; 0], and g_k = ⁰S_kᵀ Y_c ⁰a.
        let a_g = Motion::new(-model.gravity, Vec3::zeros());
        for k in 0..nv {
            self.g[k] = data.o_s[k].dot(&data.o_ycrb[model.dof_joint[k]].mul_motion(&a_g));
        }

        // J, J̇ v, ẋ.
        frame_jacobian(model, data, q, self.frame, ReferenceFrame::LocalWorldAligned);
        self.placement = data.o_m_f[self.frame];
        for (i, &r) in self.rows.iter().enumerate() {
            for &k in &self.support {
                self.jacobian[(i, k)] = data.jacobian[(r, k)]; // the other columns stay zero
            }
        }
        let a = frame_jacobian_drift(model, data, q, v, self.frame, ReferenceFrame::LocalWorldAligned).to_vec6();
        for (i, &r) in self.rows.iter().enumerate() {
            self.drift[i] = a[r];
        }
        self.velocity.gemv(1.0, &self.jacobian, &DVectorView::from_slice(v, nv), 0.0);

        // M⁻¹ Jᵀ by the sparse factor, column by column; J M⁻¹ Jᵀ over J's support. (Plain loops: for
        // m ≥ 6 nalgebra's gemm goes to matrixmultiply, which allocates packing buffers.)
        let m = self.rows.len();
        for i in 0..m {
            let col = &mut self.minv_jt.as_mut_slice()[i * nv..(i + 1) * nv];
            col.fill(0.0);
            for &k in &self.support {
                col[k] = self.jacobian[(i, k)];
            }
            cholesky::solve(model, data, col);
        }
        if !self.couplings.is_empty() {
            self.constrain_minv_jt(model, data);
        }
        for i in 0..m {
            for j in i..m {
                let x: f64 = self.support.iter().map(|&k| self.jacobian[(i, k)] * self.minv_jt[(k, j)]).sum();
                self.lambda_inv[(i, j)] = x;
                self.lambda_inv[(j, i)] = x;
            }
        }
        self.factor_lambda();
        for j in 0..m {
            for k in 0..nv {
                self.jbar[(k, j)] = (0..m).map(|i| self.minv_jt[(k, i)] * self.lambda[(i, j)]).sum();
            }
        }

        // μ = Λ (J M⁻¹ (h − g) − J̇ v), p = Λ J M⁻¹ g, with J M⁻¹ b = (M⁻¹ Jᵀ)ᵀ b.
        self.tmp_nv.copy_from(&self.h);
        self.tmp_nv -= &self.g;
        self.tmp_m.copy_from(&self.drift);
        self.tmp_m.gemv_tr(1.0, &self.minv_jt, &self.tmp_nv, -1.0);
        self.mu.gemv(1.0, &self.lambda, &self.tmp_m, 0.0);
        self.tmp_m.gemv_tr(1.0, &self.minv_jt, &self.g, 0.0);
        self.p.gemv(1.0, &self.lambda, &self.tmp_m, 0.0);
    }

    /// With couplings, `M⁻¹ Jᵀ` into `M_c⁻¹ Jᵀ = M⁻¹ Jᵀ − A S⁻¹ (C M⁻¹ Jᵀ)`, `A = M⁻¹ Cᵀ`, `S = C A` (see
    /// the module's doc; `data.mass_factor` holds the factor of `M + A_rotor`).
    fn constrain_minv_jt(&mut self, model: &Model, data: &Data) {
        let (nv, nc) = (model.nv, self.couplings.len());
        // C x for row r: x_s − m x_p.
        let c_times = |cp: &[(usize, usize, f64)], x: &[f64], r: usize| {
            let (p, s, mult) = cp[r];
            x[s] - mult * x[p]
        };
        for (r, &(p, s, mult)) in self.couplings.iter().enumerate() {
            let col = &mut self.a_c.as_mut_slice()[r * nv..(r + 1) * nv];
            col.fill(0.0);
            col[s] = 1.0;
            col[p] = -mult;
            cholesky::solve(model, data, col);
        }
        for r in 0..nc {
            for c in 0..nc {
                self.s_c[(r, c)] = c_times(&self.couplings, &self.a_c.as_slice()[c * nv..(c + 1) * nv], r);
            }
        }
        // S is symmetric positive definite (C has full row rank): factored in place, no allocation.
        let ch = Cholesky::new_unchecked(std::mem::take(&mut self.s_c));
        for i in 0..self.rows.len() {
            for r in 0..nc {
                self.tmp_c[r] = c_times(&self.couplings, &self.minv_jt.as_slice()[i * nv..(i + 1) * nv], r);
            }
            ch.solve_mut(&mut self.tmp_c);
            for r in 0..nc {
                let z = self.tmp_c[r];
                for k in 0..nv {
                    self.minv_jt[(k, i)] -= self.a_c[(k, r)] * z;
                }
            }
        }
        self.s_c = ch.unpack_dirty();
    }

    /// The motors' command `u = Gᵀ τ` of the last torque (`out`: one entry per independent coordinate,
    /// `τ` itself without couplings; see the module's doc on coupled joints).
    pub fn motor_torques(&self, out: &mut [f64]) {
        self.reduction.reduce_force(self.tau.as_slice(), out);
    }

    /// `Λ = (J M⁻¹ Jᵀ + δ I)⁻¹`, `δ = 0` unless a Cholesky pivot is below `singular_threshold · max diag`.
    fn factor_lambda(&mut self) {
        let m = self.rows.len();
        // (The floor on the scale keeps Λ finite when the task rows of J vanish.)
        let scale = (0..m).map(|i| self.lambda_inv[(i, i)]).fold(0.0, f64::max).max(f64::EPSILON);
        let floor = self.singular_threshold * scale;
        self.chol.copy_from(&self.lambda_inv);
        let mut ch = Cholesky::new_unchecked(std::mem::take(&mut self.chol));
        let pivot = (0..m).map(|i| ch.l_dirty()[(i, i)].powi(2)).fold(f64::INFINITY, |a, b| if b.is_finite() { a.min(b) } else { 0.0 });
        self.regularization = 0.0;
        if pivot < floor {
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
                assert_eq!(t0.len(), self.tau.len(), "tau_null must have nv entries");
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
            for &k in &self.support {
                out[k] -= self.jacobian[(i, k)] * s;
            }
        }
    }

    /// Task acceleration `ẍ = J v̇ + J̇ v` of a generalized acceleration `vdot` into `out` (`m`).
    pub fn task_acceleration(&self, vdot: &[f64], out: &mut [f64]) {
        for (i, o) in out[..self.rows.len()].iter_mut().enumerate() {
            *o = self.drift[i] + self.support.iter().map(|&k| self.jacobian[(i, k)] * vdot[k]).sum::<f64>();
        }
    }

    /// The velocity coordinates of the frame's joint chain (the nonzero columns of `J`).
    pub fn support(&self) -> &[usize] {
        &self.support
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::{difference, random_configuration, rnea};
    use crate::contact::Ground;
    use crate::model::nao::{standing_configuration, NAO_URDF};
    use crate::rng::Rng;
    use crate::sim::{Sim, SimOptions};
    use std::f64::consts::PI;

    /// The NAO with its torso welded to the world.
    fn fixed_nao() -> Model {
        Model::from_urdf_str(NAO_URDF, false).unwrap()
    }

    /// `(M + A)⁻¹ b` by a dense Cholesky, independent of the sparse factor.
    fn dense_solve(data: &Data, armature: &[f64], b: &DVector<f64>) -> DVector<f64> {
        let mut m = data.mass_matrix.clone();
        for (k, a) in armature.iter().enumerate() {
            m[(k, k)] += a;
        }
        Cholesky::new(m).unwrap().solve(b)
    }

    fn rand_vec(rng: &mut Rng, n: usize) -> DVector<f64> {
        DVector::from_fn(n, |_, _| rng.range(-1.0, 1.0))
    }

    #[test]
    fn log3_inverts_the_exponential() {
        let mut rng = Rng::new(3);
        for k in 0..200 {
            let axis = Vec3::new(rng.normal(), rng.normal(), rng.normal()).normalize();
            let angle = if k < 20 { PI - 1e-9 * k as f64 } else { rng.range(0.0, PI) };
            let w = axis * angle;
            let r = *Rotation3::new(w).matrix();
            assert!((log3(&r) - w).norm() < 1e-7 * (1.0 + angle), "{angle}: {:?} vs {:?}", log3(&r), w);
        }
        assert_eq!(log3(&Mat3::identity()), Vec3::zeros());
    }

    /// `v̇` of the coupled dynamics `M v̇ + h = τ + Cᵀ λ`, `C v̇ = 0` by a dense LU of the KKT system,
    /// independent of the law's constrained inverse inertia.
    fn coupled_acceleration(model: &Model, data: &Data, armature: &[f64], h: &DVector<f64>, tau: &DVector<f64>) -> DVector<f64> {
        let (nv, nc) = (model.nv, model.declarations.couplings.len());
        let mut k = DMatrix::zeros(nv + nc, nv + nc);
        let mut rhs = DVector::zeros(nv + nc);
        for i in 0..nv {
            for j in 0..nv {
                k[(i, j)] = data.mass_matrix[(i, j)] + if i == j { armature[i] } else { 0.0 };
            }
            rhs[i] = tau[i] - h[i];
        }
        for (r, c) in model.declarations.couplings.iter().enumerate() {
            let (p, s) = c.dofs(model);
            for (col, x) in [(s, 1.0), (p, -c.multiplier)] {
                k[(nv + r, col)] = x;
                k[(col, nv + r)] = x;
            }
        }
        k.lu().solve(&rhs).unwrap().rows(0, nv).into_owned()
    }

    /// With a coupling (the NAO's hip yaw-pitch pair, on the fixed-base NAO) the law's torque gives
    /// `ẍ = ẍ_ref` on the coupled robot — also through the motors, `τ = B u` with `u = Gᵀ τ` — its
    /// null-space torques move no task, and the coupling holds (`C v̇ = 0`), for a task whose chain holds
    /// the primary joint and one whose chain holds the secondary.
    #[test]
    fn the_law_with_a_coupling_tracks_through_the_motors() {
        let mut model = fixed_nao();
        crate::model::nao::declare_nao_hip_yaw_pitch(&mut model).unwrap();
        let b = super::super::actuation::Reduction::actuation_matrix(&model);
        let nv = model.nv;
        let mut data = Data::new(&model);
        let mut rng = Rng::new(5);
        let mut q = vec![0.0; model.nq];
        for name in ["l_sole", "r_sole"] {
            let mut osc = OperationalSpace::for_frame(&model, name, &POSE).unwrap();
            osc.armature = vec![0.005; nv];
            osc.damping = vec![0.05; nv];
            let mut tried = 0;
            while tried < 10 {
                random_configuration(&model, || rng.uniform(), &mut q);
                let mut v = rand_vec(&mut rng, nv);
                model.enforce_couplings(&mut q, Some(v.as_mut_slice()));
                osc.update(&model, &mut data, &q, v.as_slice());
                if osc.regularization > 0.0 {
                    continue;
                }
                tried += 1;
                let xdd_ref = rand_vec(&mut rng, 6);
                let tau_null = rand_vec(&mut rng, nv);
                let tau = DVector::from_column_slice(osc.torque_for(xdd_ref.as_slice(), Some(tau_null.as_slice())));
                let mut u = vec![0.0; b.ncols()];
                osc.motor_torques(&mut u);
                let through_motors = &b * DVector::from_vec(u);
                for t in [&tau, &through_motors] {
                    let vdot = coupled_acceleration(&model, &data, &osc.armature, &osc.h, t);
                    let mut xdd = [0.0; 6];
                    osc.task_acceleration(vdot.as_slice(), &mut xdd);
                    let err = xdd.iter().zip(xdd_ref.iter()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                    assert!(err < 1e-8 * (1.0 + xdd_ref.amax()), "{name}: ẍ − ẍ_ref = {err}");
                    let (p, s) = model.declarations.couplings[0].dofs(&model);
                    assert!((vdot[s] - vdot[p]).abs() < 1e-9, "{name}: the coupling moved");
                }
                // The null-space projection moves no task on the coupled robot.
                let mut nt = vec![0.0; nv];
                osc.project_null(tau_null.as_slice(), &mut nt);
                let zero = DVector::zeros(nv);
                let a0 = coupled_acceleration(&model, &data, &osc.armature, &zero, &DVector::from_vec(nt));
                let mut xdd = [0.0; 6];
                osc.task_acceleration(a0.as_slice(), &mut xdd);
                let drift: f64 = (0..6).map(|i| (xdd[i] - osc.drift[i]).abs()).fold(0.0, f64::max);
                assert!(drift < 1e-9 * (1.0 + tau_null.amax()), "{name}: null-space torque moved the task by {drift}");
            }
        }
    }

    /// Λ⁻¹ = J M⁻¹ Jᵀ and J̄ = M⁻¹ Jᵀ Λ against a dense solve of M, Λ Λ⁻¹ = I, J J̄ = I,
    /// J M⁻¹ (I − Jᵀ J̄ᵀ) τ = 0, the law gives ẍ = ẍ_ref, μ(v = 0) = 0 and p = Λ J M⁻¹ g, at random configurations, for position, pose and a row subset, with and without a
    /// drive model.
    #[test]
    fn task_space_identities_on_random_configurations() {
        let model = fixed_nao();
        let mut data = Data::new(&model);
        let nv = model.nv;
        let mut rng = Rng::new(17);
        let mut worst = [0.0f64; 6];
        let mut worst_abs_null = 0.0f64;
        let cases: [(&str, &[usize], f64, f64); 5] =
            [("l_gripper", &POSITION, 0.005, 0.05), ("l_gripper", &POSITION, 0.0, 0.0), ("l_gripper", &POSE, 0.005, 0.05), ("r_gripper", &[0, 2, 4], 0.005, 0.0), ("gaze", &ORIENTATION[1..], 0.005, 0.05)];
        for (name, rows, arm, damp) in cases {
            let mut osc = OperationalSpace::for_frame(&model, name, rows).unwrap();
            osc.armature = vec![arm; nv];
            osc.damping = vec![damp; nv];
            let m = osc.dim();
            let mut q = vec![0.0; model.nq];
            let (mut tried, mut draws) = (0, 0);
            while tried < 20 {
                draws += 1;
                assert!(draws < 200, "{name} {rows:?}: too many near-singular draws");
                random_configuration(&model, || rng.uniform(), &mut q);
                let v = rand_vec(&mut rng, nv);
                osc.update(&model, &mut data, &q, v.as_slice());
                if osc.regularization > 0.0 {
                    continue; // near-singular draw: identities hold only up to δ
                }
                tried += 1;
                let eye = DMatrix::<f64>::identity(m, m);
                let e_lambda = (&osc.lambda * &osc.lambda_inv - &eye).amax();
                let e_jjbar = (&osc.jacobian * &osc.jbar - &eye).amax();
                // Λ⁻¹ and J̄ against their definitions through an independent dense solve of (M + A):
                // Λ⁻¹ = J (M + A)⁻¹ Jᵀ, J̄ = (M + A)⁻¹ Jᵀ Λ (the two identities above hold for any M⁻¹).
                let mut minv_jt = DMatrix::<f64>::zeros(nv, m);
                for i in 0..m {
                    let col = dense_solve(&data, &osc.armature, &osc.jacobian.row(i).transpose());
                    minv_jt.set_column(i, &col);
                }
                let li = &osc.jacobian * &minv_jt;
                let e_li = (&osc.lambda_inv - &li).amax() / (1.0 + li.amax());
                let jbar = &minv_jt * &osc.lambda;
                let e_jbar = (&osc.jbar - &jbar).amax() / (1.0 + jbar.amax());
                assert!(e_li < 1e-10 && e_jbar < 1e-8, "{name} {rows:?}: Λ⁻¹ {e_li:e}, J̄ {e_jbar:e} against the dense solve");
                // Null-space torque: no task acceleration (relative to what τ itself would give).
                let tau = rand_vec(&mut rng, nv);
                let mut nt = vec![0.0; nv];
                osc.project_null(tau.as_slice(), &mut nt);
                let acc_null = (&osc.jacobian * dense_solve(&data, &osc.armature, &DVector::from_column_slice(&nt))).amax();
                let acc_tau = (&osc.jacobian * dense_solve(&data, &osc.armature, &tau)).amax();
                // The law: ẍ = J (M + A)⁻¹ (τ − h − D v) + J̇ v = ẍ_ref for any τ_null.
                let xdd_ref = rand_vec(&mut rng, m) * 3.0;
                let t = DVector::from_column_slice(osc.torque_for(xdd_ref.as_slice(), Some(tau.as_slice())));
                let vdot = dense_solve(&data, &osc.armature, &(t - &osc.h));
                let mut xdd = vec![0.0; m];
                osc.task_acceleration(vdot.as_slice(), &mut xdd);
                let e_law = (DVector::from_column_slice(&xdd) - &xdd_ref).amax() / (1.0 + xdd_ref.amax());
                // At rest: μ = 0, p = Λ J M⁻¹ g with g from RNEA.
                osc.update(&model, &mut data, &q, &vec![0.0; nv]);
                rnea(&model, &mut data, &q, &vec![0.0; nv], &vec![0.0; nv]);
                let g = DVector::from_column_slice(&data.tau);
                let p = &osc.lambda * (&osc.jacobian * dense_solve(&data, &osc.armature, &g));
                let e_p = (&osc.p - &p).amax() / (1.0 + p.amax());
                let e_mu = osc.mu.amax() / (1.0 + p.amax());
                let e = [e_lambda, e_jjbar, acc_null / acc_tau.max(1.0), e_law, e_p, e_mu];
                for (w, x) in worst.iter_mut().zip(e) {
                    *w = w.max(x);
                }
                worst_abs_null = worst_abs_null.max(acc_null);
                // The 6-D hand pose is poorly conditioned (LWristYaw and LHand turn about parallel axes
                // 12 mm apart), hence 1e-8 on the inverse; the null-space acceleration is held to 1e-10.
                assert!(e_lambda < 1e-8 && e_jjbar < 1e-8 && acc_null < 1e-10 * acc_tau.max(1.0) && e_law < 1e-8 && e_p < 1e-9 && e_mu < 1e-9, "{name} {rows:?}: {e:?}");
            }
        }
        eprintln!(
            "worst: Λ·Λ⁻¹−I {:.1e}, J J̄−I {:.1e}, |J M⁻¹ N τ|/max(1,|J M⁻¹ τ|) {:.1e} (absolute {:.1e}, τ ∈ [−1, 1]), law {:.1e}, p {:.1e}, μ(v=0) {:.1e}",
            worst[0], worst[1], worst[2], worst_abs_null, worst[3], worst[4], worst[5]
        );
    }

    #[test]
    fn singular_task_is_damped() {
        // The wrist has 5 joints above it: a 6-D pose task there is rank deficient everywhere.
        let model = fixed_nao();
        let mut data = Data::new(&model);
        let mut osc = OperationalSpace::for_frame(&model, "l_wrist", &POSE).unwrap();
        osc.armature = vec![0.005; model.nv];
        let q = standing_configuration(&model);
        osc.update(&model, &mut data, &q, &vec![0.1; model.nv]);
        let d = osc.regularization;
        assert!(d > 0.0 && osc.lambda.iter().all(|x| x.is_finite()) && osc.mu.iter().all(|x| x.is_finite()));
        // Damped: Λ = (J M⁻¹ Jᵀ + δ I)⁻¹, so J J̄ = I − δ Λ.
        let m = osc.dim();
        let e = (&osc.jacobian * &osc.jbar - (DMatrix::identity(m, m) - &osc.lambda * d)).amax();
        assert!(e < 1e-9, "{e}");
        eprintln!("l_wrist pose: δ = {d:.2e}, |Λ| = {:.2e}", osc.lambda.amax());
    }

    /// The NAO's left-arm posture of the tracking tests: elbow bent, hand in front of the shoulder.
    fn arm_posture(model: &Model) -> Vec<f64> {
        let mut q = standing_configuration(model);
        for (name, x) in [("LShoulderPitch", 0.3), ("LShoulderRoll", 0.3), ("LElbowYaw", -1.0), ("LElbowRoll", -1.0), ("LWristYaw", 0.0), ("LHand", 0.5)] {
            q[model.joints[model.joint_id(name).unwrap()].idx_q] = x;
        }
        q
    }

    /// The welded NAO in the arm posture, ground 10 m below, default drives and joint stops.
    fn fixed_nao_sim() -> Sim {
        fixed_nao_sim_with(SimOptions { ground: Ground { normal: Vec3::z(), offset: -10.0 }, ..SimOptions::default() })
    }

    fn fixed_nao_sim_with(options: SimOptions) -> Sim {
        let mut sim = Sim::new(fixed_nao(), options).unwrap();
        let q0 = arm_posture(&sim.model());
        sim.reset_to(&q0, &vec![0.0; sim.model().nv]).unwrap();
        sim
    }

    /// An OSC of `frame` with the simulator's drive model.
    fn osc_for(sim: &Sim, frame: &str, rows: &[usize]) -> OperationalSpace {
        let mut osc = OperationalSpace::for_frame(&sim.model(), frame, rows).unwrap();
        for &k in sim.actuated_dofs() {
            osc.armature[k] = sim.options().actuators.armature;
            osc.damping[k] = sim.options().actuators.damping;
        }
        osc
    }

    const RADIUS: f64 = 0.05;
    const FREQ: f64 = 0.5;
    const SETTLE: f64 = 1.0;
    const PERIODS: f64 = 2.0;

    struct Run {
        /// Hand position error after the settle, per step.
        errors: Vec<Vec3>,
        max_err: f64,
        rms_err: f64,
        /// Largest |τ_k| / effort limit, steps where the drive would clip, steps with a damped Λ.
        torque_ratio: f64,
        saturated: usize,
        regularized: usize,
        /// RMS posture error of the joints outside the left arm and of the left arm, at start and end.
        posture_other: (f64, f64),
        posture_arm: (f64, f64),
    }

    /// The left hand on a 5 cm circle at 0.5 Hz in the vertical plane x = x₀ through the hand's start,
    /// `x_d = c − r [0, cos ωt, sin ωt]` (analytic `ẋ_d`, `ẍ_d` fed forward),
    /// with or without the posture torque in the null space.
    fn track_circle(with_posture: bool, options: SimOptions) -> Run {
        let mut sim = fixed_nao_sim_with(options);
        let model = sim.model().clone();
        let nv = model.nv;
        let mut data = Data::new(&model);
        let mut osc = osc_for(&sim, "l_gripper", &POSITION);
        let gains = TaskGains::critically_damped(60.0, 0.0);
        let q0 = sim.q().to_vec();
        osc.update(&model, &mut data, &q0, &vec![0.0; nv]);
        let p0 = osc.placement.trans;
        // Centred one radius outward (+y) of the start, so the hand starts on the circle and stays clear
        // of LShoulderRoll's inward stop (−0.31 rad).
        let centre = p0 + Vec3::new(0.0, RADIUS, 0.0);
        let w = 2.0 * PI * FREQ;

        // Posture: every joint 0.25 rad away from its start (alternating sign, inside the limits);
        // K = 2 N·m/rad per N·m of effort limit, damping ratio 0.7 on the joint's own inertia.
        let mut q_posture = q0.clone();
        let (mut kp, mut kd) = (vec![0.0; nv], vec![0.0; nv]);
        crate::algorithms::crba(&model, &mut data, &q0);
        for (i, j) in model.joints.iter().enumerate().skip(1) {
            let (iq, k) = (j.idx_q, j.idx_v);
            let (lo, hi) = (model.lower_limit[iq] + 0.1, model.upper_limit[iq] - 0.1);
            let x = q0[iq] + if i % 2 == 0 { 0.25 } else { -0.25 };
            q_posture[iq] = if x > hi || x < lo { q0[iq] - (x - q0[iq]) } else { x };
            kp[k] = 2.0 * model.effort_limit[k];
            kd[k] = 2.0 * 0.7 * (kp[k] * (data.mass_matrix[(k, k)] + osc.armature[k])).sqrt();
        }
        let arm = osc.support().to_vec(); // the left arm's coordinates
        let in_arm = |k: usize| arm.contains(&k);
        let posture_rms = |q: &[f64], arm: bool| {
            let mut dq = vec![0.0; nv];
            difference(&model, q, &q_posture, &mut dq);
            let sel: Vec<f64> = (0..nv).filter(|&k| in_arm(k) == arm).map(|k| dq[k]).collect();
            (sel.iter().map(|x| x * x).sum::<f64>() / sel.len() as f64).sqrt()
        };
        let start = (posture_rms(&q0, false), posture_rms(&q0, true));

        let dt = sim.options().dt;
        let steps = ((SETTLE + PERIODS / FREQ) / dt).round() as usize;
        let (mut errors, mut torque_ratio, mut saturated, mut regularized) = (Vec::new(), 0.0f64, 0, 0);
        let (mut q, mut v, mut dq, mut t_null, mut u) = (vec![0.0; model.nq], vec![0.0; nv], vec![0.0; nv], vec![0.0; nv], vec![0.0; sim.nu()]);
        for step in 0..steps {
            q.copy_from_slice(sim.q());
            v.copy_from_slice(sim.v());
            let t = step as f64 * dt;
            osc.update(&model, &mut data, &q, &v);
            let (c, s) = (-(w * t).cos(), -(w * t).sin());
            let target = TaskTarget::position(centre + Vec3::new(0.0, c, s) * RADIUS, Vec3::new(0.0, -s, c) * (RADIUS * w), Vec3::new(0.0, -c, -s) * (RADIUS * w * w));
            if t >= SETTLE - 1e-9 {
                errors.push(target.placement.trans - osc.placement.trans);
            }
            regularized += (osc.regularization > 0.0) as usize;
            let tau = if with_posture {
                difference(&model, &q, &q_posture, &mut dq);
                for k in 0..nv {
                    t_null[k] = kp[k] * dq[k] - kd[k] * v[k];
                }
                osc.control(&target, &gains, Some(&t_null))
            } else {
                osc.control(&target, &gains, None)
            };
            for (i, &k) in sim.actuated_dofs().iter().enumerate() {
                u[i] = tau[k];
                torque_ratio = torque_ratio.max(tau[k].abs() / model.effort_limit[k]);
                saturated += (sim.options().actuators.saturate(&model, k, tau[k], v[k]) != tau[k]) as usize;
            }
            sim.step(&u).unwrap();
        }
        let norms: Vec<f64> = errors.iter().map(|e| e.norm()).collect();
        let max_err = norms.iter().cloned().fold(0.0, f64::max);
        let rms_err = (norms.iter().map(|x| x * x).sum::<f64>() / norms.len() as f64).sqrt();
        let end = (posture_rms(sim.q(), false), posture_rms(sim.q(), true));
        Run { errors, max_err, rms_err, torque_ratio, saturated, regularized, posture_other: (start.0, end.0), posture_arm: (start.1, end.1) }
    }

    #[test]
    fn left_hand_tracks_a_circle_and_the_null_space_does_not_disturb_it() {
        let options = *fixed_nao_sim().options();
        let a = track_circle(false, options);
        let b = track_circle(true, options);
        let diff = a.errors.iter().zip(&b.errors).map(|(x, y)| (x - y).norm()).fold(0.0, f64::max);
        for (name, r) in [("no τ_null", &a), ("posture τ_null", &b)] {
            eprintln!(
                "{name}: hand error max {:.3} mm rms {:.3} mm; max |τ|/limit {:.2}, clipped {}, damped {}; posture rms other joints {:.3} → {:.3} rad, left arm {:.3} → {:.3} rad",
                r.max_err * 1e3,
                r.rms_err * 1e3,
                r.torque_ratio,
                r.saturated,
                r.regularized,
                r.posture_other.0,
                r.posture_other.1,
                r.posture_arm.0,
                r.posture_arm.1
            );
        }
        eprintln!("max |e_with − e_without| = {:.4} mm", diff * 1e3);
        for r in [&a, &b] {
            assert!(r.max_err < 5e-3 && r.saturated == 0 && r.regularized == 0 && r.torque_ratio < 1.0);
        }
        assert!(diff < 1e-3);
        // The posture torque visibly moves the joints (the non-task ones nearly to the posture).
        assert!(b.posture_other.1 < 0.3 * b.posture_other.0 && b.posture_arm.1 < 0.8 * b.posture_arm.0, "{:?} {:?}", b.posture_other, b.posture_arm);

        // What is left is the plant's Coulomb friction (not in the controller's model) and, without
        // τ_null, the arm's null space sagging onto LElbowYaw's stop. Without those two the law is exact
        // up to the time step: the same runs on a frictionless plant without stops.
        let ideal = SimOptions { joint_stops: false, actuators: crate::sim::ActuatorOptions { coulomb: 0.0, ..options.actuators }, ..options };
        let a = track_circle(false, ideal);
        let b = track_circle(true, ideal);
        let diff = a.errors.iter().zip(&b.errors).map(|(x, y)| (x - y).norm()).fold(0.0, f64::max);
        eprintln!("frictionless, no stops: hand error max {:.4} / {:.4} mm (without / with τ_null), max |e_with − e_without| = {:.4} mm", a.max_err * 1e3, b.max_err * 1e3, diff * 1e3);
        assert!(a.max_err < 5e-5 && b.max_err < 5e-5 && diff < 1e-5);
    }

    /// Orientation rows: the hand turns to a rotated target (log₃ error, world axes) and holds it.
    /// (Fixed base: `q` and `v` index alike.)
    #[test]
    fn hand_orientation_converges() {
        let mut sim = fixed_nao_sim();
        let model = sim.model().clone();
        let mut data = Data::new(&model);
        let mut osc = osc_for(&sim, "l_gripper", &ORIENTATION);
        let q0 = sim.q().to_vec();
        osc.update(&model, &mut data, &q0, &vec![0.0; model.nv]);
        let turn = *Rotation3::new(Vec3::new(0.15, -0.2, 0.1)).matrix();
        let target = TaskTarget::at_rest(SE3::new(turn * osc.placement.rot, osc.placement.trans));
        let gains = TaskGains::critically_damped(0.0, 20.0);
        let (mut q, mut v, mut t_null) = (vec![0.0; model.nq], vec![0.0; model.nv], vec![0.0; model.nv]);
        let mut errors = Vec::new();
        for _ in 0..2000 {
            q.copy_from_slice(sim.q());
            v.copy_from_slice(sim.v());
            osc.update(&model, &mut data, &q, &v);
            errors.push(log3(&(target.placement.rot * osc.placement.rot.transpose())).norm());
            // Null space: gravity (Jᵀ p + N g = g) and a weak hold of the start posture.
            for k in 0..model.nv {
                t_null[k] = osc.g[k] + 0.5 * (q0[k] - q[k]) - 0.05 * v[k];
            }
            let tau: Vec<f64> = osc.control(&target, &gains, Some(&t_null)).to_vec();
            sim.step(&tau).unwrap();
        }
        eprintln!("orientation error {:.3} rad → {:.2e} rad after 0.5 s, {:.2e} after 2 s", errors[0], errors[500], errors[1999]);
        // The tail is slowed by the drives' regularized Coulomb friction (0.4 N·m·s/rad below 0.05 rad/s).
        assert!(errors[500] < 0.1 * errors[0] && errors[1999] < 1e-3);
    }
}
