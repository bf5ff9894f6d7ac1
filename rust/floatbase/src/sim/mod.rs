//! The simulator: a model standing on a ground plane, stepped at a fixed time step by a velocity-level,
//! contact-aware semi-implicit Euler scheme (Stewart & Trinkle 1996; Anitescu & Potra 1997), the
//! scheme of MuJoCo, Bullet and ODE, with the contact problem solved exactly per step:
//!
//! 1. `M' = M + A + dt K` (armature `A`, implicit damping and friction slope `K`), factored sparsely;
//! 2. free velocity `v_f = v + dt M'⁻¹ (Sᵀ τ − h(q, v) + τ_passive + J_pushᵀ F)`;
//! 3. constraint rows `J` for ground contacts (normal and two tangents per point) and joint stops, with
//!    `b = J v_f + stabilization`; impulses `λ` from PGS on the Delassus operator `W = J M'⁻¹ Jᵀ`
//!    (built from the factor: `W = Zᵀ D⁻¹ Z`, `Z = L⁻ᵀ Jᵀ`);
//! 4. `v⁺ = v_f + M'⁻¹ Jᵀ λ`, `q⁺ = q ⊕ dt v⁺`;
//! 5. for a floating base, the base velocity is corrected so the world momentum equals the momentum
//!    before the step plus the step's external impulses (gravity, contacts, pushes), which the
//!    continuous dynamics conserve and the discrete update keeps only to O(dt²).
//!
//! Joint couplings the model declares (`q_s = m q_p + o`, the NAO's one hip yaw-pitch motor) are exact
//! joint-equality constraints, eliminated rather than solved iteratively: with `G` the couplings' rows
//! (`G v = v_s − m v_p`), `A = M'⁻¹ Gᵀ` and `S = G A`, every velocity update is projected M'-orthogonally
//! onto `G v⁺ = −φ/dt` (`φ` the couplings' violation), `v ← v − A S⁻¹ (G v + φ/dt)`, and the contact
//! problem sees the constrained inverse inertia `M'⁻¹ − A S⁻¹ Aᵀ`, i.e. `W − (J A) S⁻¹ (J A)ᵀ`. So
//! `φ` is zero to rounding after every step, whatever the contacts, stops and pushes do, and the
//! constraint's impulse is that of an ideal linkage (no work). A coupled pair has one actuator, on the
//! primary; its armature, damping and friction are the one drive's.
//!
//! Why a velocity-level complementarity solve rather than a compliant (spring–damper) contact: it gives
//! true stiction (a resting contact has zero slip velocity, not a creep set by a spring), contact forces
//! inside the Coulomb cone by construction, no penetration beyond the stabilization term, and no stiff
//! springs to limit the step: the NAO stands still at 1 ms and the forces it reports are those that hold
//! it. Speculative contacts (points within `contact_margin` above the ground) let an impact be stopped
//! within the step it happens in.

pub mod actuators;
mod constraints;
pub mod sensors;
mod spec;

pub use actuators::{ActuatorOptions, Drive};
pub use spec::SimKwargs;

use crate::algorithms::momentum::momentum_from_composites;
use crate::algorithms::{cholesky, compute_all_terms, integrate, world_momentum};
use crate::contact::solver::{self, Block, Settings};
use crate::contact::{detect, Contact, Ground};
use crate::model::{Data, JointKind, Model, ModelError};
use crate::rng::Rng;
use crate::spatial::{Force, Inertia, Mat3, Motion, Vec3, SE3};
use std::fmt;

/// Simulation settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimOptions {
    /// Time step (s); 1 ms by default, SL's servo rate.
    pub dt: f64,
    /// Coulomb friction coefficient between the robot and the ground.
    pub friction: f64,
    pub ground: Ground,
    pub gravity: Vec3,
    /// Points closer than this to the ground (m) enter the contact problem.
    pub contact_margin: f64,
    /// Fraction of a penetration removed per step (Baumgarte-style stabilization), in [0, 1].
    pub stabilization: f64,
    /// Joint position limits act as hard stops.
    pub joint_stops: bool,
    pub actuators: ActuatorOptions,
    pub solver: Settings,
    /// Standard deviations of the sensor noise: gyrometer (rad/s), accelerometer (m/s²), FSR (N).
    pub gyro_noise: f64,
    pub accelerometer_noise: f64,
    pub fsr_noise: f64,
    /// Seed of the sensor noise.
    pub seed: u64,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            dt: 0.001,
            friction: 0.8,
            ground: Ground::default(),
            gravity: Vec3::new(0.0, 0.0, -9.81),
            contact_margin: 0.002,
            stabilization: 0.2,
            joint_stops: true,
            actuators: ActuatorOptions::default(),
            solver: Settings::default(),
            gyro_noise: 0.0,
            accelerometer_noise: 0.0,
            fsr_noise: 0.0,
            seed: 0,
        }
    }
}

impl SimOptions {
    /// Checks every value: what [`Sim::new`] and [`Sim::set_options`] accept (an error naming the option).
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |m: String| Err(SimError::Invalid(m));
        if !(self.dt > 0.0 && self.dt <= 1.0) {
            return bad(format!("dt must be in (0, 1] s, got {:?}", self.dt));
        }
        let a = &self.actuators;
        for (name, x) in [
            ("friction", self.friction),
            ("contact_margin", self.contact_margin),
            ("damping", a.damping),
            ("coulomb", a.coulomb),
            ("armature", a.armature),
            ("kp", a.kp),
            ("kd", a.kd),
            ("gyro_noise", self.gyro_noise),
            ("accelerometer_noise", self.accelerometer_noise),
            ("fsr_noise", self.fsr_noise),
            ("solver_tolerance", self.solver.tolerance),
        ] {
            if !(x >= 0.0 && x.is_finite()) {
                return bad(format!("{name} must be a finite number >= 0, got {x}"));
            }
        }
        if !(a.coulomb_velocity > 0.0 && a.coulomb_velocity.is_finite()) {
            return bad(format!("coulomb_velocity must be positive and finite, got {}", a.coulomb_velocity));
        }
        if !(0.0..=1.0).contains(&self.stabilization) {
            return bad(format!("stabilization must be in [0, 1], got {}", self.stabilization));
        }
        if self.solver.max_iterations == 0 {
            return bad("solver_iterations must be at least 1".into());
        }
        if !self.gravity.iter().all(|x| x.is_finite()) {
            return bad("gravity must be finite".into());
        }
        let nrm = self.ground.normal.norm();
        if !((nrm - 1.0).abs() < 1e-9) || !self.ground.offset.is_finite() {
            return bad(format!("the ground normal must be a unit vector and its offset finite, got norm {nrm}, offset {}", self.ground.offset));
        }
        Ok(())
    }
}

/// Why a step did not go through.
#[derive(Clone, Debug, PartialEq)]
pub enum SimError {
    /// The state became non-finite; the simulator keeps the last finite state.
    Diverged { time: f64 },
    Invalid(String),
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Diverged { time } => write!(f, "the simulation diverged at t = {time} s"),
            SimError::Invalid(m) => write!(f, "{m}"),
        }
    }
}

impl std::error::Error for SimError {}

impl From<ModelError> for SimError {
    fn from(e: ModelError) -> Self {
        SimError::Invalid(e.to_string())
    }
}

/// A force applied to a body through its centre of mass for a number of steps.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Push {
    pub joint: usize,
    /// World force (N).
    pub force: Vec3,
    pub steps_left: usize,
}

/// A contact of the last step and the force the ground exerted there.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactForce {
    pub contact: Contact,
    pub normal: Vec3,
    /// World force on the robot (N), `λ / dt`.
    pub force: Vec3,
}

/// Everything that determines the future: restoring it replays bit for bit.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SimState {
    pub q: Vec<f64>,
    pub v: Vec<f64>,
    pub time: f64,
    pub steps: u64,
    pub pushes: Vec<Push>,
    pub contacts: Vec<ContactForce>,
    /// Contact impulses `[λₙ, λₜ₁, λₜ₂]` of the last step, the next step's warm start.
    pub warm: Vec<(usize, u8, [f64; 3])>,
    pub imu: sensors::ImuState,
    pub rng: Rng,
    /// The position drive's targets (`nu`, in `actuated_dofs` order): the last command of a step with
    /// [`Drive::Position`], the reset posture after a reset.
    pub targets: Vec<f64>,
    /// The position drive's stiffness per actuator (`nu`, each in [0, 1]; 1 by default), set with
    /// [`Sim::set_stiffness`] and held until changed (a reset keeps it).
    pub stiffness: Vec<f64>,
}

/// A model on the ground with its state and all scratch space.
#[derive(Clone, Debug)]
pub struct Sim {
    /// Private: set through [`Sim::set_options`] and [`Sim::set_inertia`], which validate and keep the
    /// model's gravity the options'.
    model: Model,
    options: SimOptions,
    data: Data,
    state: SimState,
    actuated: Vec<usize>,
    imu_frames: Option<(usize, usize)>,
    feet: Vec<sensors::Foot>,
    /// The torque each drive delivered in the last step (`nu`; zeros before the first step or after a
    /// reset): the saturated command with torque drives, the PD's torque with position drives.
    drive_torques: Vec<f64>,
    /// Each drive's implicit slope in `q̇` in the last step (`nu`; the position drive's while unsaturated).
    drive_slopes: Vec<f64>,
    // Per-step scratch, kept to avoid allocating in the loop.
    tau_full: Vec<f64>,
    v_free: Vec<f64>,
    rows: constraints::Rows,
    /// Every joint's path: the coordinates of it and its ancestors.
    paths: Vec<Vec<usize>>,
    distances: Vec<f64>,
    blocks: Vec<Block>,
    w: nalgebra::DMatrix<f64>,
    b: Vec<f64>,
    lambda: Vec<f64>,
    u: Vec<f64>,
    work: Vec<f64>,
    q_next: Vec<f64>,
    detected: Vec<Contact>,
    new_contacts: Vec<ContactForce>,
    new_warm: Vec<(usize, u8, [f64; 3])>,
    couplings: Couplings,
    /// The last step's momentum correction: |Δh|, the world momentum's mismatch (a 6-vector, N·s and
    /// N·m·s) that the base-velocity correction of step 5 removed; the integrator's error, O(dt²) a step.
    momentum_correction: f64,
}

/// Scratch of the couplings' elimination (see the module's documentation); empty without couplings.
#[derive(Clone, Debug, Default)]
struct Couplings {
    /// `(primary dof, secondary dof, multiplier, primary q index, secondary q index, offset)`.
    pairs: Vec<(usize, usize, f64, usize, usize, f64)>,
    /// `A = M'⁻¹ Gᵀ`, one column of `nv` per coupling.
    a: Vec<f64>,
    /// Cholesky factor of `S = G A` (lower, row-major `k × k`).
    s: Vec<f64>,
    /// Per constraint row, `L_S⁻¹ (J A)ᵀ` (`k` entries a row).
    ja: Vec<f64>,
    /// `k` scratch values.
    tmp: Vec<f64>,
}

impl Couplings {
    fn new(model: &Model) -> Couplings {
        let pairs: Vec<_> = model
            .declarations
            .couplings
            .iter()
            .map(|c| {
                let ((p, s), (pq, sq)) = (c.dofs(model), c.coordinates(model));
                (p, s, c.multiplier, pq, sq, c.offset)
            })
            .collect();
        let k = pairs.len();
        Couplings { a: vec![0.0; k * model.nv], s: vec![0.0; k * k], tmp: vec![0.0; k], ja: Vec::new(), pairs }
    }
    fn g_dot(&self, i: usize, x: &[f64]) -> f64 {
        let (p, s, m, ..) = self.pairs[i];
        x[s] - m * x[p]
    }
    /// `A` and the factor of `S`, from the factored `M'` in `data`.
    fn prepare(&mut self, model: &Model, data: &Data) {
        let (k, nv) = (self.pairs.len(), model.nv);
        for i in 0..k {
            let (p, s, m, ..) = self.pairs[i];
            let a = &mut self.a[i * nv..(i + 1) * nv];
            a.iter_mut().for_each(|x| *x = 0.0);
            a[s] = 1.0;
            a[p] = -m;
            cholesky::solve(model, data, a);
        }
        for i in 0..k {
            for j in 0..=i {
                let mut x = self.g_dot(i, &self.a[j * nv..(j + 1) * nv]);
                for l in 0..j {
                    x -= self.s[i * k + l] * self.s[j * k + l];
                }
                self.s[i * k + j] = if i == j { x.max(f64::MIN_POSITIVE).sqrt() } else { x / self.s[j * k + j] };
            }
        }
    }
    /// `tmp ← L_S⁻¹ tmp`.
    fn forward(&mut self) {
        let k = self.pairs.len();
        for i in 0..k {
            let mut x = self.tmp[i];
            for l in 0..i {
                x -= self.s[i * k + l] * self.tmp[l];
            }
            self.tmp[i] = x / self.s[i * k + i];
        }
    }
    /// `x ← x − A S⁻¹ (G x + r)`, `r = φ(q)/dt` when `q_dt = Some((q, dt))`, else zero.
    fn project(&mut self, x: &mut [f64], q_dt: Option<(&[f64], f64)>) {
        let (k, nv) = (self.pairs.len(), x.len());
        if k == 0 {
            return;
        }
        for i in 0..k {
            let mut r = self.g_dot(i, x);
            if let Some((q, dt)) = q_dt {
                let (_, _, m, pq, sq, o) = self.pairs[i];
                r += (q[sq] - m * q[pq] - o) / dt;
            }
            self.tmp[i] = r;
        }
        self.forward();
        // tmp ← L_S⁻ᵀ tmp, so that tmp = S⁻¹ (G x + r).
        for i in (0..k).rev() {
            let mut y = self.tmp[i];
            for l in i + 1..k {
                y -= self.s[l * k + i] * self.tmp[l];
            }
            self.tmp[i] = y / self.s[i * k + i];
        }
        for i in 0..k {
            let t = self.tmp[i];
            x.iter_mut().zip(&self.a[i * nv..(i + 1) * nv]).for_each(|(xk, ak)| *xk -= ak * t);
        }
    }
}

impl Sim {
    /// A simulator of `model` at rest in its neutral configuration.
    pub fn new(mut model: Model, options: SimOptions) -> Result<Sim, SimError> {
        options.validate()?;
        model.gravity = options.gravity;
        let data = Data::new(&model);
        let actuated = model.actuated_dofs();
        let couplings = Couplings::new(&model);
        // The sensors the model declares (the simulator knows no robot by name).
        let imu_frames = model.declarations.imu.as_ref().map(|i| (i.gyro_frame, i.accelerometer_frame));
        let feet = model.declarations.force_pads.iter().map(|p| sensors::Foot { sole_geometry: p.geometry, fsr_frames: p.frames }).collect();
        let paths = constraints::joint_paths(&model);
        let (nq, nv) = (model.nq, model.nv);
        let state = SimState {
            q: model.neutral(),
            v: vec![0.0; nv],
            time: 0.0,
            steps: 0,
            pushes: Vec::new(),
            contacts: Vec::new(),
            warm: Vec::new(),
            imu: sensors::ImuState::default(),
            rng: Rng::new(options.seed),
            targets: Vec::new(),
            stiffness: vec![1.0; actuated.len()],
        };
        let nu = actuated.len();
        let mut sim = Sim {
            model,
            options,
            data,
            state,
            actuated,
            imu_frames,
            feet,
            drive_torques: vec![0.0; nu],
            drive_slopes: vec![0.0; nu],
            tau_full: vec![0.0; nv],
            v_free: vec![0.0; nv],
            rows: constraints::Rows::default(),
            paths,
            distances: Vec::new(),
            blocks: Vec::new(),
            // Room for 64 constraint rows before the Delassus buffer grows.
            w: nalgebra::DMatrix::from_vec(0, 0, Vec::with_capacity(64 * 64)),
            b: Vec::new(),
            lambda: Vec::new(),
            u: Vec::new(),
            work: vec![0.0; nv],
            q_next: vec![0.0; nq],
            detected: Vec::new(),
            new_contacts: Vec::new(),
            new_warm: Vec::new(),
            couplings,
            momentum_correction: 0.0,
        };
        let q = sim.state.q.clone();
        sim.reset_to(&q, &vec![0.0; nv])?;
        Ok(sim)
    }

    /// The world momentum's mismatch the last step corrected (|Δh| of its step 5; 0 before the first step,
    /// always 0 without a floating base): what the integration alone would have lost or gained, O(dt²) a
    /// step. A diagnostic: not part of the state.
    pub fn last_momentum_correction(&self) -> f64 {
        self.momentum_correction
    }

    /// Number of actuated coordinates (the length of `tau` in [`Sim::step`]).
    pub fn nu(&self) -> usize {
        self.actuated.len()
    }
    /// The coordinate (`v` index) of each actuator: actuator `i` drives coordinate `actuated_dofs()[i]`.
    pub fn actuated_dofs(&self) -> &[usize] {
        &self.actuated
    }
    /// The torques the drives delivered in the last step (`nu`, N·m, in `actuated_dofs` order; zeros
    /// after a reset): the command as saturated with [`Drive::Torque`]; with [`Drive::Position`] the PD's
    /// torque as the step integrated it, `kp (q* − q̄) − kd q̇⁺` (at the end-of-step speed, see
    /// `ActuatorOptions::position_drive`), or its cap. Passive damping and friction are not included.
    pub fn drive_torques(&self) -> &[f64] {
        &self.drive_torques
    }
    /// The position of each actuated coordinate at `q` (`nu`, rad or m, in `actuated_dofs` order; a
    /// continuous joint's angle in (−π, π]): what the position drives compare their targets with.
    pub fn actuator_positions_into(&self, q: &[f64], out: &mut [f64]) {
        for (o, &k) in out.iter_mut().zip(&self.actuated) {
            *o = coordinate_position(&self.model, q, k);
        }
    }
    /// The simulated model (with the options' gravity).
    pub fn model(&self) -> &Model {
        &self.model
    }
    pub fn options(&self) -> &SimOptions {
        &self.options
    }
    /// Replaces the options, checked as [`Sim::new`] checks them (on an error nothing changes); the
    /// model's gravity becomes the new options', and a changed `seed` restarts the sensor noise as
    /// [`Sim::seed`] does. The state is kept.
    pub fn set_options(&mut self, options: SimOptions) -> Result<(), SimError> {
        options.validate()?;
        let reseed = options.seed != self.options.seed;
        self.options = options;
        self.model.gravity = options.gravity;
        if reseed {
            self.seed(options.seed);
        }
        Ok(())
    }
    /// Sets the inertia of the body of joint `joint` (in that joint's frame), e.g. to randomize masses:
    /// a finite mass > 0 with a finite centre of mass and a rotational inertia about it that is
    /// symmetric and positive semi-definite (on an error nothing changes).
    pub fn set_inertia(&mut self, joint: usize, inertia: Inertia) -> Result<(), SimError> {
        if joint == 0 || joint >= self.model.njoints() {
            return Err(SimError::Invalid(format!("no body of joint {joint} (joints 1 to {})", self.model.njoints() - 1)));
        }
        let i = inertia.rot_com();
        let finite = inertia.mass.is_finite() && inertia.h.iter().chain(inertia.rot_o.iter()).all(|x| x.is_finite());
        let symmetric = (i - i.transpose()).amax() <= 1e-12 * i.amax().max(f64::MIN_POSITIVE);
        let psd = symmetric && i.symmetric_eigenvalues().min() >= -1e-12 * i.trace().abs();
        if !(finite && inertia.mass > 0.0 && psd) {
            return Err(SimError::Invalid(format!(
                "the inertia of joint {joint}'s body must have a finite mass > 0 and a symmetric positive semi-definite rotational inertia, got mass {}",
                inertia.mass
            )));
        }
        self.model.inertias[joint] = inertia;
        Ok(())
    }
    /// The position drive's targets (see [`SimState::targets`]): `step(sim.targets().to_vec())` holds them.
    pub fn targets(&self) -> &[f64] {
        &self.state.targets
    }
    /// The position drive's stiffness per actuator, in [0, 1].
    pub fn stiffness(&self) -> &[f64] {
        &self.state.stiffness
    }
    /// Sets the position drive's stiffness per actuator (`nu` numbers in [0, 1], in `actuated_dofs`
    /// order): the fraction of each joint's effort limit its PD may use, as the NAO's stiffness is. Held
    /// until changed, resets included; part of the state. Only with [`Drive::Position`].
    pub fn set_stiffness(&mut self, stiffness: &[f64]) -> Result<(), SimError> {
        if self.options.actuators.drive != Drive::Position {
            return Err(SimError::Invalid("the stiffness is the position drive's: this simulator has drive='torque'".into()));
        }
        if stiffness.len() != self.actuated.len() {
            return Err(SimError::Invalid(format!("stiffness must have {} entries, got {}", self.actuated.len(), stiffness.len())));
        }
        if let Some(x) = stiffness.iter().find(|x| !(0.0..=1.0).contains(*x)) {
            return Err(SimError::Invalid(format!("stiffness must be in [0, 1], got {x}")));
        }
        self.state.stiffness.copy_from_slice(stiffness);
        Ok(())
    }
    pub fn q(&self) -> &[f64] {
        &self.state.q
    }
    pub fn v(&self) -> &[f64] {
        &self.state.v
    }
    pub fn time(&self) -> f64 {
        self.state.time
    }
    pub fn data(&self) -> &Data {
        &self.data
    }
    /// Contacts of the last step with their forces.
    pub fn contacts(&self) -> &[ContactForce] {
        &self.state.contacts
    }
    pub fn get_state(&self) -> SimState {
        self.state.clone()
    }
    pub fn set_state(&mut self, state: &SimState) -> Result<(), SimError> {
        if state.q.len() != self.model.nq || state.v.len() != self.model.nv {
            return Err(SimError::Invalid("the state belongs to another model".into()));
        }
        let nu = self.actuated.len();
        if state.targets.len() != nu || state.stiffness.len() != nu {
            return Err(SimError::Invalid(format!("the state has {} targets and {} stiffnesses for {nu} actuators", state.targets.len(), state.stiffness.len())));
        }
        if !state.targets.iter().all(|x| x.is_finite()) || !state.stiffness.iter().all(|x| (0.0..=1.0).contains(x)) {
            return Err(SimError::Invalid("the state's targets must be finite and its stiffnesses in [0, 1]".into()));
        }
        self.state.clone_from(state);
        Ok(())
    }

    /// The declared IMU's readings now (`None` for a model that declares none).
    pub fn imu(&mut self) -> Option<sensors::ImuReading> {
        let frames = self.imu_frames?;
        let mut r = sensors::imu_reading(&self.model, &mut self.data, &self.state.q, &self.state.v, frames, &self.state.imu, &self.options.gravity);
        let (sg, sa) = (self.options.gyro_noise, self.options.accelerometer_noise);
        if sg > 0.0 || sa > 0.0 {
            let rng = &mut self.state.rng;
            r.gyro += Vec3::new(rng.normal(), rng.normal(), rng.normal()) * sg;
            r.accelerometer += Vec3::new(rng.normal(), rng.normal(), rng.normal()) * sa;
        }
        Some(r)
    }

    /// The declared force pads (N), four per sole in the order FL, FR, RL, RR, the soles in the order
    /// declared (the NAO: left foot first), from the contact forces of the last step (empty for a model
    /// that declares none).
    pub fn fsr(&mut self) -> Vec<f64> {
        let mut out = Vec::new();
        self.fsr_into(&mut out);
        out
    }

    /// [`Sim::fsr`] into `out` (cleared first; no allocation when it has the capacity).
    pub fn fsr_into(&mut self, out: &mut Vec<f64>) {
        out.clear();
        if self.feet.is_empty() {
            return;
        }
        crate::algorithms::forward_kinematics(&self.model, &mut self.data, &self.state.q);
        self.fsr_from_placements(out);
    }

    /// The IMU reading and the FSR readings into `fsr` from one kinematics pass (as [`Sim::imu`] then
    /// [`Sim::fsr_into`]; the scratch `data` is left with the placements of the current `q`).
    pub(crate) fn imu_and_fsr(&mut self, fsr: &mut Vec<f64>) -> Option<sensors::ImuReading> {
        let imu = self.imu();
        fsr.clear();
        if self.feet.is_empty() {
            return imu;
        }
        if imu.is_none() {
            crate::algorithms::forward_kinematics(&self.model, &mut self.data, &self.state.q);
        }
        self.fsr_from_placements(fsr);
        imu
    }

    fn fsr_from_placements(&mut self, out: &mut Vec<f64>) {
        // Only the sensor frames are read.
        for foot in &self.feet {
            for &f in &foot.fsr_frames {
                let fr = &self.model.frames[f];
                self.data.o_m_f[f] = self.data.o_m_i[fr.parent_joint].compose(&fr.placement);
            }
        }
        let frame = self.options.ground.frame();
        let tangents = (frame.column(0).into_owned(), frame.column(1).into_owned());
        for foot in &self.feet {
            out.extend_from_slice(&foot.fsr(&self.data, &self.state.contacts, tangents));
        }
        if self.options.fsr_noise > 0.0 {
            for x in out.iter_mut() {
                *x = (*x + self.options.fsr_noise * self.state.rng.normal()).max(0.0);
            }
        }
    }

    /// Restarts the sensor-noise stream from `seed`.
    pub fn seed(&mut self, seed: u64) {
        self.options.seed = seed;
        self.state.rng = Rng::new(seed);
    }

    /// Puts the robot at `q, v` (no contacts yet, no pushes, time 0).
    pub fn reset_to(&mut self, q: &[f64], v: &[f64]) -> Result<(), SimError> {
        if q.len() != self.model.nq || v.len() != self.model.nv {
            return Err(SimError::Invalid(format!("q and v must have {} and {} entries", self.model.nq, self.model.nv)));
        }
        self.state.q.copy_from_slice(q);
        self.state.v.copy_from_slice(v);
        self.model.enforce_couplings(&mut self.state.q, Some(&mut self.state.v));
        self.state.time = 0.0;
        self.state.steps = 0;
        self.state.pushes.clear();
        self.state.contacts.clear();
        self.state.warm.clear();
        self.drive_torques.fill(0.0);
        self.state.imu = sensors::ImuState::default();
        if let Some((_, acc)) = self.imu_frames {
            self.state.imu.point_velocity = sensors::frame_point_velocity(&self.model, &mut self.data, &self.state.q, &self.state.v, acc);
        }
        self.state.imu.initialized = false;
        self.state.targets.clear();
        for &k in &self.actuated {
            self.state.targets.push(coordinate_position(&self.model, q, k));
        }
        Ok(())
    }

    /// The configuration `q` lowered or raised along the ground normal so that the lowest collision point
    /// touches the ground (floating base only; `q` is returned unchanged otherwise).
    pub fn on_ground(&mut self, q: &[f64]) -> Vec<f64> {
        let mut q = q.to_vec();
        if !self.model.has_floating_base() || self.model.geometries.is_empty() {
            return q;
        }
        crate::algorithms::forward_kinematics(&self.model, &mut self.data, &q);
        detect(&self.model, &self.data, &self.options.ground, f64::INFINITY, &mut self.detected);
        let lowest = self.detected.iter().map(|c| c.distance).fold(f64::INFINITY, f64::min);
        if lowest.is_finite() {
            let n = self.options.ground.normal;
            for k in 0..3 {
                q[k] -= n[k] * lowest;
            }
        }
        q
    }

    /// Standing at rest: the model's declared standing configuration (the neutral one if it declares
    /// none) with the lowest points on the ground.
    pub fn reset_standing(&mut self) -> Result<(), SimError> {
        let q0 = self.model.standing();
        let q = self.on_ground(&q0);
        let v = vec![0.0; self.model.nv];
        self.reset_to(&q, &v)
    }

    /// Applies `impulse` (N·s, world) to the body of joint `joint` through its centre of mass, spread
    /// evenly over `duration` seconds (at least one step).
    pub fn push(&mut self, joint: usize, impulse: Vec3, duration: f64) -> Result<(), SimError> {
        if joint == 0 || joint >= self.model.njoints() {
            return Err(SimError::Invalid(format!("no body of joint {joint} to push")));
        }
        if !(duration >= 0.0 && duration.is_finite()) || !impulse.iter().all(|x| x.is_finite()) {
            return Err(SimError::Invalid("push impulse and duration must be finite, duration >= 0".into()));
        }
        let steps = ((duration / self.options.dt).round() as usize).max(1);
        let force = impulse / (steps as f64 * self.options.dt);
        self.state.pushes.push(Push { joint, force, steps_left: steps });
        Ok(())
    }

    /// One time step with the actuator command `u` (`nu` entries, in `actuated_dofs` order): joint torques
    /// (N·m) with [`Drive::Torque`], joint position targets (rad) with [`Drive::Position`] — kept as
    /// [`Sim::targets`], so a caller holds them between control updates by passing them again.
    pub fn step(&mut self, u: &[f64]) -> Result<(), SimError> {
        let position = self.options.actuators.drive == Drive::Position;
        let name = if position { "targets" } else { "tau" };
        if u.len() != self.actuated.len() {
            return Err(SimError::Invalid(format!("{name} must have {} entries, got {}", self.actuated.len(), u.len())));
        }
        if let Some(k) = u.iter().position(|x| !x.is_finite()) {
            return Err(SimError::Invalid(format!("{name}[{k}] is not finite")));
        }
        let dt = self.options.dt;
        let nv = self.model.nv;
        let model = &self.model;
        let data = &mut self.data;
        let st = &mut self.state;
        let act = &self.options.actuators;

        // 1. Dynamics at (q, v): M (leaves placements, world columns, composite inertias), h.
        compute_all_terms(model, data, &st.q, &st.v);
        let floating = model.has_floating_base();
        let h_before = if floating { momentum_from_composites(model, data, &st.v) } else { Force::zero() };
        data.mass_factor.copy_from(&data.mass_matrix);
        self.tau_full.iter_mut().for_each(|x| *x = 0.0);
        // Actuator i drives coordinate k = actuated[i]: its torque, and the slopes in q̇ (passive, and the
        // position drive's while unsaturated) that the step treats implicitly on M's diagonal.
        for (i, &k) in self.actuated.iter().enumerate() {
            let qd = st.v[k];
            let (passive, slope) = act.passive(qd);
            let (tau, drive_slope) = if position {
                let error = coordinate_error(model, &st.q, k, u[i]);
                act.position_drive(model, k, dt, error, qd, st.stiffness[i])
            } else {
                (act.saturate(model, k, u[i], qd), 0.0)
            };
            self.tau_full[k] = tau + passive;
            self.drive_torques[i] = tau;
            self.drive_slopes[i] = drive_slope;
            data.mass_factor[(k, k)] += act.armature + dt * (slope + drive_slope);
        }
        cholesky::factor(model, &mut data.mass_factor);

        // 2. Free velocity, with the pushes' generalized forces.
        let mut external = Force::zero(); // world wrench of the pushes, about the origin
        for k in 0..nv {
            self.work[k] = self.tau_full[k] - data.tau[k];
        }
        for p in st.pushes.iter() {
            let com = data.o_m_i[p.joint].act_point(&model.inertias[p.joint].com());
            add_point_force(model, data, p.joint, &com, &p.force, &mut self.work);
            external += Force::at_point(p.force, &com);
        }
        cholesky::solve(model, data, &mut self.work);
        for k in 0..nv {
            self.v_free[k] = st.v[k] + dt * self.work[k];
        }
        let coupled = !self.couplings.pairs.is_empty();
        if coupled {
            self.couplings.prepare(model, data);
            self.couplings.project(&mut self.v_free, Some((&st.q, dt)));
        }

        // 3. Constraint rows: contacts, then joint stops.
        detect(model, data, &self.options.ground, self.options.contact_margin, &mut self.detected);
        let frame: Mat3 = self.options.ground.frame();
        let dirs = [frame.column(2).into_owned(), frame.column(0).into_owned(), frame.column(1).into_owned()];
        self.rows.clear();
        self.distances.clear();
        self.blocks.clear();
        for c in &self.detected {
            self.blocks.push(Block::Friction { start: self.rows.len(), mu: self.options.friction });
            for (r, d) in dirs.iter().enumerate() {
                self.rows.push_point(data, &self.paths[c.joint], c.joint, &c.point, d);
                self.distances.push(if r == 0 { c.distance } else { f64::NAN });
            }
        }
        if self.options.joint_stops {
            for (i, j) in model.joints.iter().enumerate().skip(1) {
                if !matches!(j.kind, JointKind::Revolute(_) | JointKind::Prismatic(_)) {
                    continue;
                }
                let (qk, k) = (st.q[j.idx_q], j.idx_v);
                let (lo, hi) = (model.lower_limit[j.idx_q], model.upper_limit[j.idx_q]);
                let reach = st.v[k].abs() * dt + 1e-3;
                for (dist, sign) in [(qk - lo, 1.0), (hi - qk, -1.0)] {
                    if dist.is_finite() && dist < reach {
                        self.blocks.push(Block::Unilateral { start: self.rows.len() });
                        self.rows.push_coordinate(&self.paths[i], i, k, sign);
                        self.distances.push(dist);
                    }
                }
            }
        }
        let nrows = self.rows.len();

        // 4. Delassus operator and impulses.
        let mut contact_impulse = Force::zero();
        if nrows > 0 {
            let erp = self.options.stabilization;
            self.b.clear();
            for r in 0..nrows {
                let mut s = self.rows.dot(&self.paths, r, &self.v_free);
                let d = self.distances[r];
                if !d.is_nan() {
                    s += if d >= 0.0 { d / dt } else { erp * d / dt };
                }
                self.b.push(s);
            }
            if coupled {
                // (J A) before the rows turn into Z, for W − (J A) S⁻¹ (J A)ᵀ.
                let c = &mut self.couplings;
                let k = c.pairs.len();
                c.ja.clear();
                for r in 0..nrows {
                    for i in 0..k {
                        c.tmp[i] = self.rows.dot(&self.paths, r, &c.a[i * nv..(i + 1) * nv]);
                    }
                    c.forward();
                    c.ja.extend_from_slice(&c.tmp);
                }
            }
            // W, less (J A) S⁻¹ (J A)ᵀ with couplings.
            let correction = coupled.then_some((self.couplings.ja.as_slice(), self.couplings.pairs.len()));
            self.rows.delassus(model, data, &self.paths, correction, &mut self.w);
            // Warm start from the last step's impulses at the same points.
            self.lambda.clear();
            self.lambda.resize(nrows, 0.0);
            self.u.clear();
            self.u.resize(nrows, 0.0);
            for (i, c) in self.detected.iter().enumerate() {
                if let Some((_, _, l)) = st.warm.iter().find(|(g, f, _)| *g == c.geometry && *f == c.feature) {
                    self.lambda[3 * i..3 * i + 3].copy_from_slice(l);
                }
            }
            solver::solve(&self.w, &self.b, &self.blocks, &self.options.solver, &mut self.lambda, &mut self.u);
            // v⁺ = v_f + L⁻¹ D⁻¹ Z λ.
            self.rows.scaled_impulse(&self.paths, &self.lambda, &mut self.work);
            cholesky::solve_l(model, data, &mut self.work);
            self.couplings.project(&mut self.work, None);
            for k in 0..nv {
                self.v_free[k] += self.work[k];
            }
        }
        self.new_warm.clear();
        self.new_contacts.clear();
        for (i, c) in self.detected.iter().enumerate() {
            let l = [self.lambda[3 * i], self.lambda[3 * i + 1], self.lambda[3 * i + 2]];
            self.new_warm.push((c.geometry, c.feature, l));
            let f = dirs[0] * l[0] + dirs[1] * l[1] + dirs[2] * l[2];
            contact_impulse += Force::at_point(f, &c.point);
            self.new_contacts.push(ContactForce { contact: *c, normal: dirs[0], force: f / dt });
        }

        // 5. Integrate and keep the world momentum.
        integrate(model, &st.q, &self.v_free, dt, &mut self.q_next);
        if floating {
            // Composite inertia of the root's subtree (the whole robot) from the CRBA at q.
            let whole = data.o_ycrb[1];
            let gravity = Force::at_point(model.gravity * whole.mass, &whole.com());
            let target = h_before + (gravity + external) * dt + contact_impulse;
            let (mut h_after, total) = world_momentum(model, data, &self.q_next, &self.v_free);
            // The COM where the momentum puts it, `c⁺ = c + dt p⁺ / m` (so the angular momentum about the
            // COM is kept too): a rigid translation δ of the whole robot, which adds δ × p to the angular
            // momentum about the origin.
            let shift = whole.com() + target.lin * (dt / whole.mass) - total.com();
            let iq = model.joints[1].idx_q;
            for k in 0..3 {
                self.q_next[iq + k] += shift[k];
            }
            h_after.ang += shift.cross(&h_after.lin);
            let total = total.transformed(&SE3::from_translation(shift));
            let mut base_pose = data.o_m_i[1];
            base_pose.trans += shift;
            let dh = (target - h_after).to_vec6();
            self.momentum_correction = dh.norm();
            if let Some(ch) = total.matrix().cholesky() {
                let dv_world = Motion::from_vec6(&ch.solve(&dh));
                let base = model.joints[1].idx_v;
                let dv = base_pose.act_inv_motion(&dv_world);
                for k in 0..3 {
                    self.v_free[base + k] += dv.lin[k];
                    self.v_free[base + 3 + k] += dv.ang[k];
                }
            }
        }
        if self.q_next.iter().chain(self.v_free.iter()).any(|x| !x.is_finite()) {
            return Err(SimError::Diverged { time: st.time });
        }
        // The implicit PD's torque is taken at the end-of-step speed: what it delivered over the step.
        for ((t, s), &k) in self.drive_torques.iter_mut().zip(&self.drive_slopes).zip(&self.actuated) {
            *t -= s * (self.v_free[k] - st.v[k]);
        }
        st.q.copy_from_slice(&self.q_next);
        st.v.copy_from_slice(&self.v_free);
        if position {
            st.targets.copy_from_slice(u);
        }
        std::mem::swap(&mut st.warm, &mut self.new_warm);
        std::mem::swap(&mut st.contacts, &mut self.new_contacts);
        st.time = (st.steps + 1) as f64 * dt;
        st.steps += 1;
        st.pushes.retain_mut(|p| {
            p.steps_left -= 1;
            p.steps_left > 0
        });
        if let Some((_, acc)) = self.imu_frames {
            // The momentum pass left the world columns of q⁺ (with a fixed base, compute them).
            if !floating {
                crate::algorithms::compute_joint_jacobians(model, data, &st.q);
            }
            let vp = sensors::point_velocity_from_columns(model, data, acc, &st.v);
            st.imu.update(vp, dt);
        }
        Ok(())
    }
}

/// The position of coordinate `k` in `q`: the joint angle or displacement (a continuous joint's angle
/// in (−π, π], from its `[cos θ, sin θ]`).
fn coordinate_position(model: &Model, q: &[f64], k: usize) -> f64 {
    let j = &model.joints[model.dof_joint[k]];
    match j.kind {
        JointKind::RevoluteUnbounded(_) => q[j.idx_q + 1].atan2(q[j.idx_q]),
        _ => q[j.idx_q + (k - j.idx_v)],
    }
}

/// `target − position` of coordinate `k`, the shorter way round for a continuous joint.
fn coordinate_error(model: &Model, q: &[f64], k: usize, target: f64) -> f64 {
    let e = target - coordinate_position(model, q, k);
    match model.joints[model.dof_joint[k]].kind {
        JointKind::RevoluteUnbounded(_) => {
            let tau = std::f64::consts::TAU;
            e - tau * (e / tau).round()
        }
        _ => e,
    }
}

/// `out += J_pᵀ f`: the generalized force of a world force `f` at world point `p` on joint `joint`'s body.
fn add_point_force(model: &Model, data: &Data, joint: usize, p: &Vec3, f: &Vec3, out: &mut [f64]) {
    let mut i = joint;
    while i != 0 {
        let j = &model.joints[i];
        for k in j.idx_v..j.idx_v + j.nv() {
            let s = &data.o_s[k];
            out[k] += f.dot(&(s.lin + s.ang.cross(p)));
        }
        i = j.parent;
    }
}

#[cfg(test)]
mod tests;
