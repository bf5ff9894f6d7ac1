//! The balance controller (the lecture's NAO implementation): COG IK gives `q_des, v_des, q̈_des`, a joint
//! PD turns them into `q̈_ref = q̈_des + K_d (v_des − v) + K_p (q_des ⊖ q)`, projected to be consistent with
//! the active contacts, and the QR law turns `q̈_ref` into torques, at every servo tick. The IK state is the
//! whole desired configuration, base included; the PD on the base error acts through the contacts.
//! With joint couplings (the NAO's one hip yaw-pitch motor) the projection and the law run in the coupled
//! coordinates (`actuation`): the torques are the `nu` motor commands, `τ = B u`.

use super::actuation::Reduction;
use super::ik_tape::IkTape;
use super::cog_ik::{CogIk, FrameRow, JointRow};
use super::inverse_dynamics::{ContactQr, ForceLaw, IdSolution, InternalForces};
use super::workspace::{Mat, Vector};
use super::ContactSet;
use crate::algorithms::{compute_all_terms_with_drift, difference};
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
    /// The controller's model of the drives: rotor inertia added to `M`'s joint diagonal, and the viscous
    /// and Coulomb friction it compensates (the simulator's `ActuatorOptions` defaults).
    pub armature: f64,
    pub damping: f64,
    pub coulomb: f64,
    pub coulomb_velocity: f64,
}

impl Default for BalanceGains {
    fn default() -> Self {
        BalanceGains { kp: 400.0, kd: 40.0, com_gain: 10.0, posture_gain: 2.0, armature: 0.005, damping: 0.05, coulomb: 0.02, coulomb_velocity: 0.05 }
    }
}

/// What the task asks for at one tick.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct BalanceTargets {
    pub com: Vec3,
    pub com_vel: Vec3,
    /// Joints that follow their own trajectory (a lifted leg): coordinate, position, velocity.
    pub joints: Vec<(usize, f64, f64)>,
    /// Frames that follow a pose trajectory (a foot being put down).
    pub frames: Vec<FrameRow>,
}

/// Which floating-base inverse dynamics turns `q̈_ref` into torques, with what it reads.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InverseDynamicsLaw<'a> {
    /// The QR law (no contact forces needed).
    Qr,
    /// The force-measurement law, fed the measured wrenches of the active contacts as `λ`: `6 k` entries,
    /// `[f; n]` per active contact in the contact set's order (world axes, moments about the contact frame).
    ForceMeasurement { measured: &'a [f64] },
}

/// Everything one tick of [`BalanceController::compute`] reads besides the measured state: nothing the
/// caller sets on the controller beforehand, so nothing can be left over from an earlier tick.
#[derive(Clone, Copy, Debug)]
pub struct ControlInputs<'a> {
    pub targets: &'a BalanceTargets,
    /// Whether each contact (in `ContactSet::names` order) is held this tick.
    pub active: &'a [bool],
    pub law: InverseDynamicsLaw<'a>,
    /// An offset (`nq`) added to the posture the controller holds (a policy's residual on the joints'
    /// targets); `None`: none.
    pub posture_offset: Option<&'a [f64]>,
    /// The tick (s).
    pub dt: f64,
}

impl<'a> ControlInputs<'a> {
    /// The QR law, no posture offset.
    pub fn new(targets: &'a BalanceTargets, active: &'a [bool], dt: f64) -> ControlInputs<'a> {
        ControlInputs { targets, active, law: InverseDynamicsLaw::Qr, posture_offset: None, dt }
    }
}

/// Inputs [`BalanceController::compute`] rejects (before changing any state).
#[derive(Clone, Debug, PartialEq)]
pub enum ControlError {
    /// `q` or `v` of the wrong length.
    State { name: &'static str, expected: usize, got: usize },
    /// One flag per contact is needed.
    ActiveFlags { expected: usize, got: usize },
    /// The force-measurement law needs `6 k` measured wrench entries for `k` active contacts.
    MeasuredWrenches { expected: usize, got: usize },
    PostureOffset { expected: usize, got: usize },
    /// `dt` must be positive and finite.
    Dt(f64),
    /// The feed-forward of the plan has no measured wrenches to use: the QR law only.
    FeedforwardLaw,
}

impl std::fmt::Display for ControlError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ControlError::State { name, expected, got } => write!(f, "{name} must have {expected} entries, got {got}"),
            ControlError::ActiveFlags { expected, got } => write!(f, "active: one flag per contact ({expected}) is needed, got {got}"),
            ControlError::MeasuredWrenches { expected, got } => {
                write!(f, "measured: the force-measurement law needs the wrenches of the active contacts, {expected} entries (6 per active contact), got {got}")
            }
            ControlError::PostureOffset { expected, got } => write!(f, "posture_offset must have {expected} entries, got {got}"),
            ControlError::Dt(dt) => write!(f, "dt must be a positive finite time, got {dt}"),
            ControlError::FeedforwardLaw => write!(f, "the plan's feed-forward is the QR law's (it has no measured wrenches)"),
        }
    }
}

impl std::error::Error for ControlError {}

/// COG IK + joint PD + QR (or force-measurement) inverse dynamics.
#[derive(Clone, Debug)]
pub struct BalanceController {
    pub model: Model,
    pub gains: BalanceGains,
    /// The contact frames, and which were held at the last `compute` (set from its inputs).
    contacts: ContactSet,
    pub ik: CogIk,
    data: Data,
    m: DMatrix<f64>,
    h: DVector<f64>,
    err: Vec<f64>,
    jc: Mat,
    drift: Vector,
    rows: Vec<JointRow>,
    internal: InternalForces,
    force: ForceLaw,
    desired: DVector<f64>,
    weights: DVector<f64>,
    pub last: IdSolution,
    pub qdd_ref: DVector<f64>,
    /// Centre of a sole's support area in its frame (the sole frame's axes; the NAO's is 2 cm ahead of the
    /// ankle, along the sole's x).
    pub sole_centre: Vec3,
    last_active: Vec<bool>,
    /// The constraint set of the last tick besides the contacts: the joint-row dofs and frame-row frames.
    last_joint_rows: Vec<usize>,
    last_frame_rows: Vec<usize>,
    /// The least share of the weight each sole is given in double support (0.15): a sole the controller
    /// holds as a contact never carries zero planned load, where any torque error would tilt it on its edge.
    pub min_load_share: f64,
    /// The force-measurement law's wrenches: `w λ_measured + (1 − w) λ_QR`, with `λ_QR` the QR law's
    /// wrenches of the same tick (1, the default: the measured ones alone, the lecture's law). In a closed
    /// loop the measured wrenches answer the previous tick's torques, and with `w = 1` that loop is
    /// unstable on robots whose model or motors differ from the controller's (`ClosedLoop` sets 0.5).
    pub measured_weight: f64,
    qr: ContactQr,
    /// The couplings' `G` and the law's matrices in the coupled coordinates (`M_r, h_r, J_r, ν̈_ref`;
    /// unused without couplings).
    reduction: Reduction,
    actuated: Vec<usize>,
    m_r: DMatrix<f64>,
    h_r: DVector<f64>,
    jc_r: Mat,
    qdd_r: DVector<f64>,
    /// The force-measurement law's `λ` (a copy of the input wrenches) and its other sizes.
    measured: DVector<f64>,
    measured_parked: Vec<DVector<f64>>,
    /// The posture the controller holds (`nq`): the start configuration, then the IK's configuration at
    /// each change of the constraints. The IK's posture is set to it plus the tick's posture offset.
    posture_nominal: Vec<f64>,
    /// The IK's state for [`BalanceController::feedforward`] (`nq`, `nv`).
    plan_q: Vec<f64>,
    plan_v: Vec<f64>,
    /// The IK's run since the last restart, replayed while a run repeats it (off unless
    /// [`BalanceController::set_ik_tape`]).
    tape: IkTape,
}

impl BalanceController {
    /// A controller of `model` (its nominal model) with the soles as contacts, starting at `q0`.
    pub fn new(model: Model, contacts: ContactSet, q0: &[f64], gains: BalanceGains) -> BalanceController {
        let nv = model.nv;
        let mut ik = CogIk::new(&model, q0);
        ik.com_gain = gains.com_gain;
        ik.posture_gain = gains.posture_gain;
        let reduction = Reduction::new(&model);
        BalanceController {
            data: Data::new(&model),
            m: DMatrix::zeros(nv, nv),
            h: DVector::zeros(nv),
            err: vec![0.0; nv],
            jc: Mat::default(),
            drift: Vector::default(),
            rows: Vec::new(),
            internal: InternalForces::default(),
            force: ForceLaw::default(),
            desired: DVector::zeros(12),
            weights: DVector::zeros(12),
            last: IdSolution { tau: DVector::zeros(model.nu()), lambda: DVector::zeros(0) },
            qdd_ref: DVector::zeros(nv),
            sole_centre: Vec3::new(0.02, 0.0, 0.0),
            last_active: contacts.active.clone(),
            last_joint_rows: Vec::with_capacity(nv),
            last_frame_rows: Vec::with_capacity(8),
            min_load_share: 0.15,
            measured_weight: 1.0,
            qr: ContactQr::default(),
            m_r: DMatrix::zeros(reduction.nr(), reduction.nr()),
            h_r: DVector::zeros(reduction.nr()),
            jc_r: Mat::default(),
            qdd_r: DVector::zeros(reduction.nr()),
            reduction,
            actuated: model.actuated_dofs(),
            measured: DVector::zeros(0),
            measured_parked: Vec::new(),
            posture_nominal: q0.to_vec(),
            plan_q: Vec::with_capacity(model.nq),
            plan_v: Vec::with_capacity(nv),
            tape: IkTape::new(&model, 0),
            model,
            gains,
            contacts,
            ik,
        }
    }

    /// Back to the state [`BalanceController::new`] gives at `q0` with `gains` (all contacts active),
    /// keeping the model, the contact frames and the scratch buffers (so a restarted controller
    /// allocates nothing on the contact sets it has seen).
    pub fn restart(&mut self, q0: &[f64], gains: BalanceGains) {
        self.gains = gains;
        let fresh = CogIk::new_settings();
        self.ik.com_gain = gains.com_gain;
        self.ik.posture_gain = gains.posture_gain;
        self.ik.damping = fresh.0;
        self.ik.accel_filter = fresh.1;
        self.ik.posture.copy_from_slice(q0);
        self.ik.reset(q0);
        self.contacts.active.iter_mut().for_each(|a| *a = true);
        self.last_active.copy_from_slice(&self.contacts.active);
        self.last_joint_rows.clear();
        self.last_frame_rows.clear();
        self.min_load_share = 0.15;
        self.last.tau.fill(0.0);
        self.last.lambda.fill(0.0);
        self.qdd_ref.fill(0.0);
        self.sole_centre = Vec3::new(0.02, 0.0, 0.0);
        self.measured.fill(0.0);
        self.posture_nominal.copy_from_slice(q0);
        self.tape.restart(q0, &self.ik);
    }

    /// Records the COG IK's run since each restart, up to `capacity` ticks (0: off, the default), and
    /// replays it while a later run's inputs repeat it exactly ([`IkTape`]: bit for bit what stepping the
    /// IK gives; what an env restarted at the same pose with the same plan saves at every tick). Takes
    /// effect from the next [`BalanceController::restart`]; the memory is reserved here.
    pub fn set_ik_tape(&mut self, capacity: usize) {
        self.tape = IkTape::new(&self.model, capacity);
    }

    /// The IK's tape (see [`BalanceController::set_ik_tape`]).
    pub fn ik_tape(&self) -> &IkTape {
        &self.tape
    }

    /// The contact frames, with the flags of the last `compute` (all active after `new` or `restart`).
    pub fn contacts(&self) -> &ContactSet {
        &self.contacts
    }

    /// The posture the controller holds (`nq`), before the tick's offset.
    pub fn posture_nominal(&self) -> &[f64] {
        &self.posture_nominal
    }

    /// Checks `inputs` against the model and the contact set (nothing is changed).
    fn check(&self, q: &[f64], v: &[f64], inputs: &ControlInputs) -> Result<(), ControlError> {
        let model = &self.model;
        if q.len() != model.nq {
            return Err(ControlError::State { name: "q", expected: model.nq, got: q.len() });
        }
        if v.len() != model.nv {
            return Err(ControlError::State { name: "v", expected: model.nv, got: v.len() });
        }
        self.check_inputs(inputs)
    }

    fn check_inputs(&self, inputs: &ControlInputs) -> Result<(), ControlError> {
        let model = &self.model;
        if !(inputs.dt > 0.0 && inputs.dt.is_finite()) {
            return Err(ControlError::Dt(inputs.dt));
        }
        let n = self.contacts.frames.len();
        if inputs.active.len() != n {
            return Err(ControlError::ActiveFlags { expected: n, got: inputs.active.len() });
        }
        if let InverseDynamicsLaw::ForceMeasurement { measured } = inputs.law {
            let k = 6 * inputs.active.iter().filter(|a| **a).count();
            if measured.len() != k {
                return Err(ControlError::MeasuredWrenches { expected: k, got: measured.len() });
            }
        }
        if let Some(o) = inputs.posture_offset {
            if o.len() != model.nq {
                return Err(ControlError::PostureOffset { expected: model.nq, got: o.len() });
            }
        }
        Ok(())
    }

    /// Restarts the IK at the measured configuration.
    pub fn reset(&mut self, q: &[f64]) {
        self.ik.reset(q);
        self.ik.posture.copy_from_slice(q);
        self.posture_nominal.copy_from_slice(q);
    }

    /// Spreads the contact wrench over the two soles in proportion to where its centre of pressure lies
    /// between the sole centres (at least `min_load_share` of it on each sole), each sole
    /// pressing at its centre, using the internal-force freedom the QR law leaves; the desired split always
    /// sums to the total wrench the motion needs, so it is attainable exactly.
    /// (Reads the sole placements the last kinematics pass at the measured `q` left in `data`.)
    fn distribute(&mut self) {
        let model = &self.model;
        let mut active = [0usize; 2];
        let mut count = 0;
        for (f, _) in self.contacts.frames.iter().zip(&self.contacts.active).filter(|(_, a)| **a) {
            if count < 2 {
                active[count] = *f;
            }
            count += 1;
        }
        if count != 2 {
            return;
        }
        let p: [Vec3; 2] = active.map(|f| self.data.o_m_i[model.frames[f].parent_joint].act_point(&model.frames[f].placement.trans));
        // Each sole's centre, `sole_centre` in the sole frame's axes.
        let offset: [Vec3; 2] = active.map(|f| self.data.o_m_i[model.frames[f].parent_joint].rot * (model.frames[f].placement.rot * self.sole_centre));
        let l = &self.last.lambda;
        let part = |k: usize| (Vec3::new(l[6 * k], l[6 * k + 1], l[6 * k + 2]), Vec3::new(l[6 * k + 3], l[6 * k + 4], l[6 * k + 5]));
        // Total wrench about the world origin, and its centre of pressure on the plane of the soles.
        let (mut f, mut n) = (Vec3::zeros(), Vec3::zeros());
        for k in 0..2 {
            let (fk, nk) = part(k);
            f += fk;
            n += nk + p[k].cross(&fk);
        }
        if f.z <= 1e-6 {
            return;
        }
        let z = 0.5 * (p[0].z + p[1].z);
        let cop = Vec3::new((f.x * z - n.y) / f.z, (n.x + f.y * z) / f.z, z);
        let centre = |k: usize| p[k] + offset[k];
        let axis = centre(0) - centre(1);
        let floor = self.min_load_share.clamp(0.0, 0.5);
        let share0 = ((cop - centre(1)).xy().dot(&axis.xy()) / axis.xy().norm_squared()).clamp(floor, 1.0 - floor);
        // Each sole: its share of the force with the pressure centre at its centre, plus its share of what
        // remains of the moment about the blended centre c* (so the parts add up to the total).
        let shares = [share0, 1.0 - share0];
        let blended = centre(0) * shares[0] + centre(1) * shares[1];
        let residual = n - blended.cross(&f);
        let desired = &mut self.desired;
        let weights = &mut self.weights;
        for (k, share) in [(0, shares[0]), (1, shares[1])] {
            let fk = f * share;
            desired.rows_mut(6 * k, 3).copy_from(&fk);
            desired.rows_mut(6 * k + 3, 3).copy_from(&((centre(k) - p[k]).cross(&fk) + residual * share));
            weights.rows_mut(6 * k, 3).fill(1.0);
            weights.rows_mut(6 * k + 3, 3).fill(400.0); // (1 / 5 cm)²: a moment is a force at a lever arm
        }
        let jc = if self.reduction.is_identity() { &self.jc.m } else { &self.jc_r.m };
        self.internal.distribute_with_basis(model, jc, self.qr.null_basis(), desired, weights, &mut self.last);
    }

    /// The kinematic half of a tick alone: the COG IK advanced along the tick's targets and contacts (its
    /// own configuration, no measured state: the plan without feedback) and its configuration `q_des`
    /// returned. What a position-controlled robot can hold as joint targets.
    pub fn kinematic_plan(&mut self, inputs: &ControlInputs) -> Result<&[f64], ControlError> {
        self.check_inputs(inputs)?;
        self.step_ik(inputs);
        Ok(self.ik.q_des.as_slice())
    }

    /// The COG IK's step of a tick (inputs checked): the contacts, the posture held across constraint
    /// changes with the posture offset, the joint trajectories' rows.
    fn step_ik(&mut self, inputs: &ControlInputs) {
        let (targets, dt) = (inputs.targets, inputs.dt);
        if self.contacts.active[..] != inputs.active[..] {
            self.contacts.active.copy_from_slice(inputs.active);
        }
        let model = &self.model;
        // A change of the constraints (the contacts, or which joints and frames follow trajectories) opens
        // or closes directions of motion; holding the posture where the IK is at that moment keeps v_des
        // continuous across it (else the posture task's error in the newly free directions, e.g. a lifted
        // leg's joints when its sole switches to a Cartesian put-down, makes v_des jump).
        let joints_changed = !self.last_joint_rows.iter().copied().eq(targets.joints.iter().map(|j| j.0));
        let frames_changed = !self.last_frame_rows.iter().copied().eq(targets.frames.iter().map(|f| f.frame));
        if self.contacts.active != self.last_active || joints_changed || frames_changed {
            self.posture_nominal.copy_from_slice(&self.ik.q_des);
            self.last_active.clone_from(&self.contacts.active);
            self.last_joint_rows.clear();
            self.last_joint_rows.extend(targets.joints.iter().map(|j| j.0));
            self.last_frame_rows.clear();
            self.last_frame_rows.extend(targets.frames.iter().map(|f| f.frame));
        }
        match inputs.posture_offset {
            Some(offset) => {
                for ((p, n), o) in self.ik.posture.iter_mut().zip(&self.posture_nominal).zip(offset) {
                    *p = if *o != 0.0 { n + o } else { *n };
                }
            }
            None => self.ik.posture.copy_from_slice(&self.posture_nominal),
        }
        if self.tape.replay(model, &mut self.ik, inputs, self.gains.posture_gain) {
            return;
        }
        self.rows.clear();
        for &(dof, pos, vel) in &targets.joints {
            let iq = model.joints[model.dof_joint[dof]].idx_q;
            // Track the trajectory, correcting the IK state's drift from it.
            self.rows.push(JointRow { dof, velocity: vel + self.gains.posture_gain * 10.0 * (pos - self.ik.q_des[iq]) });
        }
        self.ik.step(model, &self.contacts, &self.rows, &targets.frames, &targets.com, &targets.com_vel, dt);
        self.tape.record(model, &self.ik);
    }

    /// Joint torques for the measured state `q, v` at one tick, from the tick's `inputs` (the targets,
    /// the contacts held, the law and its measurements, the posture offset). An input of the wrong size
    /// is an error, and the controller is left as it was.
    pub fn compute(&mut self, q: &[f64], v: &[f64], inputs: &ControlInputs) -> Result<&IdSolution, ControlError> {
        self.check(q, v, inputs)?;
        self.step_ik(inputs);
        self.inverse_dynamics(q, v, inputs);
        Ok(&self.last)
    }

    /// The feed-forward half of a tick: the COG IK advanced as in [`BalanceController::kinematic_plan`],
    /// then the law's torques at the IK's own state `(q_des, v_des)` rather than a measured one — the
    /// inverse dynamics of the planned motion with its contact forces (computed-torque feed-forward: no
    /// feedback, the PD and COG errors are zero there). What a position-controlled robot adds to its
    /// targets so that its stiff-capped drives hold the plan instead of sagging under the weight.
    pub fn feedforward(&mut self, inputs: &ControlInputs) -> Result<&IdSolution, ControlError> {
        self.check_inputs(inputs)?;
        if matches!(inputs.law, InverseDynamicsLaw::ForceMeasurement { .. }) {
            return Err(ControlError::FeedforwardLaw);
        }
        self.step_ik(inputs);
        // The state buffers are taken out of `self` for the call (no allocation: a taken Vec is empty).
        let (mut q, mut v) = (std::mem::take(&mut self.plan_q), std::mem::take(&mut self.plan_v));
        q.clear();
        q.extend_from_slice(self.ik.q_des.as_slice());
        v.clear();
        v.extend_from_slice(self.ik.v_des.as_slice());
        self.inverse_dynamics(&q, &v, inputs);
        (self.plan_q, self.plan_v) = (q, v);
        Ok(&self.last)
    }

    /// The inverse dynamics of a tick at the state `q, v` (inputs checked, the IK stepped): the joint PD
    /// about the IK's state, the law, the internal forces, friction compensation, into `self.last`.
    fn inverse_dynamics(&mut self, q: &[f64], v: &[f64], inputs: &ControlInputs) {
        let model = &self.model;
        let nv = model.nv;
        // q̈_des = a_des + K_d (v_des − v) + K_p (q_des ⊖ q), then consistent with the contacts.
        difference(model, q, &self.ik.q_des, &mut self.err);
        let qdd = &mut self.qdd_ref;
        qdd.copy_from(&self.ik.a_des);
        for k in 0..nv {
            qdd[k] += self.gains.kd * (self.ik.v_des[k] - v[k]) + self.gains.kp * self.err[k];
        }
        compute_all_terms_with_drift(model, &mut self.data, q, v);
        self.m.as_mut_slice().copy_from_slice(self.data.mass_matrix.as_slice());
        for &k in &self.actuated {
            self.m[(k, k)] += self.gains.armature;
        }
        self.h.copy_from_slice(&self.data.tau);
        let k = self.contacts.rows();
        self.contacts.jacobian_in_place(model, &mut self.data, self.jc.shaped(k, nv));
        self.contacts.drift_from_data(model, &mut self.data, self.drift.sized(k));
        // The law's matrices: the robot's, or those of the coupled coordinates.
        let coupled = !self.reduction.is_identity();
        if coupled {
            let red = &self.reduction;
            red.reduce_matrix(&self.m, &mut self.m_r);
            red.reduce_force(self.h.as_slice(), self.h_r.as_mut_slice());
            red.reduce_columns(&self.jc.m, self.jc_r.shaped(k, red.nr()));
            red.reduce_motion(qdd.as_slice(), self.qdd_r.as_mut_slice());
        }
        let (m, h, jc, qdd) = if coupled { (&self.m_r, &self.h_r, &self.jc_r.m, &mut self.qdd_r) } else { (&self.m, &self.h, &self.jc.m, qdd) };
        self.qr.factor(jc);
        self.qr.project_in_place(jc, &self.drift.v, qdd);
        self.qr.solve_into(model, m, h, qdd, &mut self.last);
        if coupled {
            self.reduction.expand_motion(self.qdd_r.as_slice(), self.qdd_ref.as_mut_slice());
        }
        if k > 6 {
            self.distribute();
        }
        if let InverseDynamicsLaw::ForceMeasurement { measured } = inputs.law {
            // (`check` matched its length to the active contacts' rows.)
            crate::control::workspace::resize_vector(&mut self.measured, &mut self.measured_parked, measured.len());
            self.measured.copy_from_slice(measured);
            let w = self.measured_weight;
            if w != 1.0 {
                // `last.lambda` holds the QR law's wrenches of this tick (after the distribution).
                for (x, p) in self.measured.iter_mut().zip(self.last.lambda.iter()) {
                    *x = w * *x + (1.0 - w) * p;
                }
            }
            let (m, h, jc, qdd) = if coupled { (&self.m_r, &self.h_r, &self.jc_r.m, &self.qdd_r) } else { (&self.m, &self.h, &self.jc.m, &self.qdd_ref) };
            self.force.solve(&self.model, m, h, jc, &self.measured, qdd, &mut self.last.tau);
            self.last.lambda.copy_from(&self.measured);
        }
        // Friction compensation: the drives' viscous and (regularized) Coulomb friction at the measured speed.
        for (i, tau) in self.last.tau.iter_mut().enumerate() {
            let qd = v[self.actuated[i]];
            let vs = self.gains.coulomb_velocity.max(1e-9);
            let coulomb = if qd.abs() < vs { self.gains.coulomb * qd / vs } else { self.gains.coulomb * qd.signum() };
            *tau += self.gains.damping * qd + coulomb;
        }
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
        let model = sim.model().clone();
        let contacts = ContactSet::nao_feet(&model).unwrap();
        let ctrl = BalanceController::new(model, contacts, sim.q(), BalanceGains::default());
        (sim, ctrl)
    }

    /// The controller's torques do not change when the whole robot (and its COG target) is turned
    /// about the vertical: gravity is vertical, the contact forces and the IK are equivariant, and the
    /// sole centres (2 cm ahead of each ankle) turn with the soles.
    #[test]
    fn the_torques_are_invariant_under_a_yaw_of_the_whole_robot() {
        let (sim, _) = standing();
        let model = sim.model().clone();
        let q = sim.q().to_vec();
        let mut data = Data::new(&model);
        let com = crate::algorithms::center_of_mass(&model, &mut data, &q);
        let yaw = nalgebra::UnitQuaternion::from_axis_angle(&Vec3::z_axis(), 1.2);
        let mut q_yaw = q.clone();
        let p = yaw * Vec3::new(q[0], q[1], q[2]);
        let r = yaw * nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[6], q[3], q[4], q[5]));
        q_yaw[..3].copy_from_slice(p.as_slice());
        q_yaw[3..7].copy_from_slice(&[r.i, r.j, r.k, r.w]);
        let v = vec![0.0; model.nv];
        let mut tau = Vec::new();
        for (q, com) in [(&q, com), (&q_yaw, yaw * com)] {
            let mut ctrl = BalanceController::new(model.clone(), ContactSet::nao_feet(&model).unwrap(), q, BalanceGains::default());
            let targets = BalanceTargets { com, ..Default::default() };
            tau.push(ctrl.compute(q, &v, &ControlInputs::new(&targets, &[true, true], 1e-3)).unwrap().tau.clone());
        }
        let diff = (&tau[0] - &tau[1]).amax();
        eprintln!("max |Δτ| under a yaw of 1.2 rad: {diff:.2e} N·m (|τ| up to {:.2})", tau[0].amax());
        assert!(diff < 1e-6, "{diff}");
    }

    /// The force-measurement law fed the wrenches the QR law planned gives the QR law's torques (both
    /// satisfy the equations of motion with those wrenches); fed the wrong number of wrenches it is an
    /// error, not a silent fall back to the QR law, and the controller is left as it was.
    #[test]
    fn the_force_law_reads_the_measured_wrenches_it_is_given() {
        let (sim, mut qr) = standing();
        let (_, mut force) = standing();
        let (q, v) = (sim.q().to_vec(), sim.v().to_vec());
        let com = crate::algorithms::center_of_mass(&qr.model, &mut Data::new(&qr.model), &q) + Vec3::new(0.01, 0.0, 0.0);
        let targets = BalanceTargets { com, ..Default::default() };
        let both = [true, true];
        let planned = qr.compute(&q, &v, &ControlInputs::new(&targets, &both, 1e-3)).unwrap().clone();
        assert_eq!(planned.lambda.len(), 12);
        let wrong = ControlInputs { law: InverseDynamicsLaw::ForceMeasurement { measured: &planned.lambda.as_slice()[..6] }, ..ControlInputs::new(&targets, &both, 1e-3) };
        assert_eq!(force.compute(&q, &v, &wrong).unwrap_err(), ControlError::MeasuredWrenches { expected: 12, got: 6 });
        let right = ControlInputs { law: InverseDynamicsLaw::ForceMeasurement { measured: planned.lambda.as_slice() }, ..wrong };
        let tau = force.compute(&q, &v, &right).unwrap().tau.clone();
        let diff = (&tau - &planned.tau).amax();
        assert!(diff < 1e-8 * planned.tau.amax().max(1.0), "force law vs QR law: {diff:.2e}");
        assert_eq!(force.last.lambda, planned.lambda);
        let mut twin = force.clone(); // sees none of the rejected ticks below
        // One sole held: 6 wrench entries are needed.
        let one = [true, false];
        let e = force.compute(&q, &v, &ControlInputs { active: &one, ..right }).unwrap_err();
        assert_eq!(e, ControlError::MeasuredWrenches { expected: 6, got: 12 });
        assert!(e.to_string().contains("6 entries"), "{e}");
        for (bad, want) in [
            (ControlInputs { active: &[true], ..right }, ControlError::ActiveFlags { expected: 2, got: 1 }),
            (ControlInputs { posture_offset: Some(&[0.0; 3]), ..right }, ControlError::PostureOffset { expected: q.len(), got: 3 }),
            (ControlInputs { dt: 0.0, ..right }, ControlError::Dt(0.0)),
        ] {
            assert_eq!(force.compute(&q, &v, &bad).unwrap_err(), want);
        }
        assert_eq!(force.compute(&q[..5], &v, &right).unwrap_err(), ControlError::State { name: "q", expected: q.len(), got: 5 });
        assert_eq!(force.contacts().active, vec![true, true], "a rejected tick changes nothing");
        // Nor the IK's state or the last output: the next valid tick is the twin's, bit for bit.
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&force.ik.q_des), bits(&twin.ik.q_des));
        assert_eq!(bits(force.last.tau.as_slice()), bits(twin.last.tau.as_slice()));
        let next = force.compute(&q, &v, &right).unwrap().tau.clone();
        let next_twin = twin.compute(&q, &v, &right).unwrap().tau.clone();
        assert_eq!(bits(next.as_slice()), bits(next_twin.as_slice()), "a rejected tick moved the controller");
    }

    /// A posture offset moves the posture the IK holds by exactly that offset, for that tick only.
    #[test]
    fn the_posture_offset_is_an_input_of_the_tick() {
        let (sim, mut ctrl) = standing();
        let (q, v) = (sim.q().to_vec(), sim.v().to_vec());
        let com = crate::algorithms::center_of_mass(&ctrl.model, &mut Data::new(&ctrl.model), &q);
        let targets = BalanceTargets { com, ..Default::default() };
        let mut offset = vec![0.0; q.len()];
        offset[10] = 0.1;
        let inputs = ControlInputs { posture_offset: Some(&offset), ..ControlInputs::new(&targets, &[true, true], 1e-3) };
        ctrl.compute(&q, &v, &inputs).unwrap();
        assert_eq!(ctrl.ik.posture[10], ctrl.posture_nominal()[10] + 0.1);
        ctrl.compute(&q, &v, &ControlInputs::new(&targets, &[true, true], 1e-3)).unwrap();
        assert_eq!(ctrl.ik.posture, ctrl.posture_nominal());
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
                frames: vec![],
            };
            let tau = ctrl.compute(sim.q(), sim.v(), &ControlInputs::new(&targets, &[true, true], 1e-3)).unwrap().tau.clone();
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

    /// The plan's feed-forward at a standing plan (no motion): a static equilibrium of the nominal robot,
    /// `h(q, 0) = Sᵀτ + J_cᵀλ` with the contact forces carrying the weight (Σ f_z = m g), and the IK
    /// advanced exactly as `kinematic_plan` advances it.
    #[test]
    fn the_feedforward_is_the_static_equilibrium_of_a_standing_plan() {
        let (sim, mut ctrl) = standing();
        let model = ctrl.model.clone();
        let mut twin = ctrl.clone();
        let com = crate::algorithms::center_of_mass(&model, &mut Data::new(&model), sim.q());
        let targets = BalanceTargets { com, ..Default::default() };
        let both = [true, true];
        let inputs = ControlInputs::new(&targets, &both, 1e-3);
        let sol = ctrl.feedforward(&inputs).unwrap().clone();
        twin.kinematic_plan(&inputs).unwrap();
        assert_eq!(ctrl.ik.q_des, twin.ik.q_des);
        let q = ctrl.ik.q_des.as_slice().to_vec();
        let mut data = Data::new(&model);
        crate::algorithms::rnea::rnea(&model, &mut data, &q, &vec![0.0; model.nv], &vec![0.0; model.nv]);
        let h = DVector::from_column_slice(&data.tau);
        let mut jc = DMatrix::zeros(12, model.nv);
        ctrl.contacts.jacobian(&model, &mut data, &q, &mut jc);
        let mut rhs = jc.transpose() * &sol.lambda;
        for (i, &k) in model.actuated_dofs().iter().enumerate() {
            rhs[k] += sol.tau[i];
        }
        // Every row but the two hip yaw-pitch joints (one motor: their rows also carry the coupling's
        // constraint force): the base's six and each other joint's.
        let coupled = |k: usize| model.joints[model.dof_joint[k]].name.contains("HipYawPitch");
        let err = (0..model.nv).filter(|&k| !coupled(k)).map(|k| (h[k] - rhs[k]).abs()).fold(0.0, f64::max);
        assert!(err < 1e-6 * h.amax(), "h - (S'tau + Jc' lambda): {err} (|h| {})", h.amax());
        let weight = model.total_mass() * 9.81;
        let fz = sol.lambda[2] + sol.lambda[8];
        assert!((fz - weight).abs() < 1e-3 * weight, "vertical contact force {fz}, weight {weight}");
    }
}
