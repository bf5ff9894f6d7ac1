//! One NAO environment: reset, step at the control rate, observation, reward, termination.

use crate::spec::SpecError;
use super::config::{push_joint, BaseLaw, EnvConfig, RandomPushKwargs, ResidualMode, ScriptedPush, TaskKind, PHASE_NAMES, TARGET_RANGE};
use crate::algorithms::center_of_mass;
use crate::control::BalanceGains;
use crate::model::nao::nao_with;
use crate::model::{Data, Model};
use crate::rng::Rng;
use crate::sim::{Drive, Sim, SimError, SimOptions};
use crate::spatial::{Inertia, Vec3};
use crate::tasks::push_recovery::fallen_with_com;
use crate::tasks::support::{normal_load, trunk_cos_tilt, SupportPolygon};
use crate::control::stepping::SteppingParams;
use crate::tasks::{ClosedLoop, Drives, LoopLaw, Phase, Residual, Stand, SteppingPlan, TaskPlan, TickError};

/// The terms of one step's reward (their sum is the reward).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RewardTerms {
    /// +1 per step alive.
    pub alive: f64,
    /// COG ground projection inside the support polygon: `0.5 clip(margin / 2 cm, −1, 1)`.
    pub com_margin: f64,
    /// Trunk upright: `0.5 cos(tilt)`.
    pub upright: f64,
    /// `−0.01 mean((τ / τ_max)²)`: the commanded torques with torque drives, the delivered ones with
    /// position drives.
    pub effort: f64,
    /// `−0.1 mean(a²)`.
    pub residual: f64,
    /// −10 on a fall.
    pub fall: f64,
}

impl RewardTerms {
    pub fn total(&self) -> f64 {
        self.alive + self.com_margin + self.upright + self.effort + self.residual + self.fall
    }
}

/// A push applied during a step.
#[derive(Clone, Debug, PartialEq)]
pub struct AppliedPush {
    pub time: f64,
    pub body: String,
    pub impulse: [f64; 3],
    pub duration: f64,
}

/// What a step returns besides the observation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepOutcome {
    pub reward: f64,
    pub terminated: bool,
    pub truncated: bool,
    pub terms: RewardTerms,
    /// The simulation diverged (the episode ends; the observation is the last finite state's).
    pub diverged: bool,
    pub pushes: Vec<AppliedPush>,
    pub phase: &'static str,
    /// Why the episode failed, when it did (`terminated`).
    pub failure: Option<Failure>,
}

/// What ends an episode as failed, in the order the step checks it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Failure {
    /// The simulation diverged.
    Diverged,
    /// The robot fell: a body other than a sole touches the ground, the trunk tilts past 0.6 rad or the COG
    /// drops below 0.18 m (`fallen_with_com`).
    Fallen,
    /// The one-leg task's lifted sole bore load: in the balance, or late in the lift (`lift_clear_after`).
    LiftedSoleDown,
}

impl Failure {
    /// The name the Python info dict gives it (`info["failure"]`).
    pub fn name(self) -> &'static str {
        match self {
            Failure::Diverged => "diverged",
            Failure::Fallen => "fallen",
            Failure::LiftedSoleDown => "lifted_sole_down",
        }
    }
}

/// The COG IK ticks an env's tape keeps at most (20 s at 1 kHz, ≈ 13 MB reserved): episodes longer than
/// that step their IK live beyond it.
const IK_TAPE_TICKS: usize = 20_000;

/// One NAO balancing environment.
#[derive(Clone, Debug)]
pub struct NaoEnv {
    pub config: EnvConfig,
    nominal: Model,
    sim: Sim,
    /// The balance controller's loop around `sim` (its drives carry the episode's motor strength and
    /// latency).
    lp: ClosedLoop,
    /// The one-leg task's plan (with `stepping`, stepping in its double-support phases).
    task: Option<TaskPlan>,
    /// With `stepping`, the double-support task's plan: standing, stepping when a push demands it.
    stepping: Option<Box<SteppingPlan>>,
    rng: Rng,
    data: Data,
    steps: usize,
    next_push: f64,
    scripted: Option<Vec<ScriptedPush>>,
    push_joints: Vec<(String, usize)>,
    com0: Vec3,
    obs: Vec<f32>,
    last_action: Vec<f32>,
    soles: [usize; 2],
    /// Configuration indices of the actuated joints, in `Sim::actuated_dofs` order.
    actuated_q: Vec<usize>,
    sole_geoms: [Option<usize>; 2],
    done: bool,
    // Per-step scratch, kept so a control step allocates nothing.
    action: Vec<f64>,
    /// The residual of a step: on the torques or the targets (`nu`), or on the posture (`nq`).
    joint_residual: Vec<f64>,
    posture_residual: Vec<f64>,
    fsr: Vec<f64>,
    q_meas: Vec<f64>,
    support: SupportPolygon,
}

impl NaoEnv {
    pub fn new(config: EnvConfig) -> Result<NaoEnv, String> {
        config.validate()?;
        let nominal = nao_with(config.shared_hip_yaw_pitch);
        let mut options = SimOptions { dt: config.sim_dt, ..SimOptions::default() };
        options.actuators.drive = config.drive;
        let sim = Sim::new(nominal.clone(), options).map_err(|e| e.to_string())?;
        let mut push_joints = Vec::new();
        for b in &config.pushes.bodies {
            let joint = push_joint(&nominal, b).map_err(|e| format!("push_bodies: {}", e.message(b)))?;
            push_joints.push((b.clone(), joint));
        }
        let soles = [nominal.frame_id("l_sole").map_err(|e| e.to_string())?, nominal.frame_id("r_sole").map_err(|e| e.to_string())?];
        let sole_geoms = ["l_sole", "r_sole"].map(|n| nominal.geometries.iter().position(|g| g.name == n));
        let q0 = sim.q().to_vec();
        let actuated_q = sim.actuated_dofs().iter().map(|&k| nominal.joints[nominal.dof_joint[k]].idx_q).collect();
        // The controller keeps the nominal robot (the simulated one is randomized at each reset).
        let mut lp = ClosedLoop::new(&sim, BalanceGains::default()).map_err(|e| e.to_string())?;
        lp.law = match config.base {
            BaseLaw::Qr => LoopLaw::Qr,
            BaseLaw::Force => LoopLaw::ForceMeasurement,
            BaseLaw::None => LoopLaw::Open,
            BaseLaw::Pose => LoopLaw::Pose,
        };
        lp.pose_feedforward = config.pose_feedforward;
        // With position drives the law runs once per control step (the DCM's cycle); with torque drives
        // at every simulator step.
        if config.drive == Drive::Position {
            lp.control_period = config.substeps();
        }
        // Where the COG IK's inputs are the plan's alone (no COG or posture residual), every episode repeats
        // its IK run: the controller replays it from a tape. With the stepping law, until its first step
        // re-anchors the IK (the tape sees the IK moved and steps it live until the next reset).
        if config.residual != ResidualMode::Cog && config.base != BaseLaw::None {
            let per_step = if config.drive == Drive::Position { 1 } else { config.substeps() };
            lp.ctrl.set_ik_tape(config.max_episode_steps.saturating_mul(per_step).min(IK_TAPE_TICKS));
        }
        let nu = sim.nu();
        let mut env = NaoEnv {
            data: Data::new(&nominal),
            nominal,
            sim,
            lp,
            task: None,
            stepping: None,
            rng: Rng::new(0),
            steps: 0,
            next_push: f64::INFINITY,
            scripted: None,
            push_joints,
            com0: Vec3::zeros(),
            obs: Vec::new(),
            last_action: Vec::new(),
            soles,
            actuated_q,
            sole_geoms,
            done: false,
            action: Vec::new(),
            joint_residual: vec![0.0; nu],
            posture_residual: vec![0.0; q0.len()],
            fsr: Vec::new(),
            q_meas: q0,
            support: SupportPolygon::default(),
            config,
        };
        env.last_action = vec![0.0; env.action_dim()];
        env.reset(Some(0), None)?;
        Ok(env)
    }

    /// Number of actuated joints.
    pub fn nu(&self) -> usize {
        self.sim.nu()
    }

    /// Whether the episode has ended (terminated or truncated) and `step` waits for a `reset`: the one
    /// record of it (the vector env and the bindings read this).
    pub fn is_done(&self) -> bool {
        self.done
    }

    pub fn action_dim(&self) -> usize {
        match self.config.residual {
            ResidualMode::Torque | ResidualMode::Target => self.nu(),
            ResidualMode::Cog => 3 + self.nu(),
        }
    }

    /// Control period (s).
    pub fn dt(&self) -> f64 {
        self.config.substeps() as f64 * self.config.sim_dt
    }

    /// The one-leg task's plan (its steps and restarts with `stepping`); `None` in the balance task.
    pub fn task_plan(&self) -> Option<&TaskPlan> {
        self.task.as_ref()
    }

    /// The stepping law's plan, where it steps: the balance task's with `stepping` (its own), the one-leg
    /// task's through its plan; `None` without stepping.
    pub fn stepping_plan(&self) -> Option<&SteppingPlan> {
        self.stepping.as_deref().or_else(|| self.task.as_ref().and_then(|t| t.stepping.as_deref()))
    }

    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    /// The observation layout.
    pub fn observation_names(&self) -> Vec<String> {
        let mut n: Vec<String> = Vec::new();
        for s in ["gyro", "accelerometer", "gravity"] {
            for a in ["x", "y", "z"] {
                n.push(format!("{s}_{a}"));
            }
        }
        let joints: Vec<String> = self.sim.actuated_dofs().iter().map(|&k| self.nominal.joints[self.nominal.dof_joint[k]].name.clone()).collect();
        n.extend(joints.iter().map(|j| format!("q_{j}")));
        n.extend(joints.iter().map(|j| format!("qd_{j}")));
        for f in ["LFsrFL", "LFsrFR", "LFsrRL", "LFsrRR", "RFsrFL", "RFsrFR", "RFsrRL", "RFsrRR"] {
            n.push(format!("fsr_{f}"));
        }
        n.push("contact_l_sole".into());
        n.push("contact_r_sole".into());
        n.extend(PHASE_NAMES.iter().map(|p| format!("phase_{p}")));
        n.push("phase_progress".into());
        for s in ["com", "com_target"] {
            for a in ["x", "y", "z"] {
                n.push(format!("{s}_{a}"));
            }
        }
        n.extend((0..self.action_dim()).map(|i| format!("previous_action_{i}")));
        n
    }

    pub fn observation(&self) -> &[f32] {
        &self.obs
    }

    /// Sets the random pushes' distribution while the env runs (a push curriculum): the keywords given
    /// replace the configuration's, checked as the constructor checks them (an error naming the keyword,
    /// the env unchanged). The next push drawn takes the new impulse range and the interval after it;
    /// `push_probability` is drawn at reset, so it applies from the next episode.
    pub fn set_random_pushes(&mut self, k: &RandomPushKwargs) -> Result<(), SpecError> {
        self.config.pushes = self.config.with_random_pushes(k)?.pushes;
        Ok(())
    }

    /// Starts an episode: reseeds when `seed` is given (else continues the stream), draws the robot's
    /// randomization and the push schedule, or takes `pushes` as the whole schedule.
    pub fn reset(&mut self, seed: Option<u64>, pushes: Option<Vec<ScriptedPush>>) -> Result<&[f32], String> {
        if let Some(p) = &pushes {
            self.check_pushes(p)?;
        }
        // Validated first, so a rejected reset changes nothing.
        if let Some(s) = seed {
            self.rng = Rng::new(s ^ 0x5EED_F10A7BA5E);
        }
        self.scripted = pushes;
        // Randomize the simulated robot (the controller keeps the nominal one).
        let r = self.config.randomization.clone();
        for i in 1..self.nominal.njoints() {
            let y = self.nominal.inertias[i];
            if y.mass <= 0.0 {
                continue;
            }
            let scale = 1.0 + r.mass * self.rng.range(-1.0, 1.0);
            let offset = Vec3::new(self.rng.range(-1.0, 1.0), self.rng.range(-1.0, 1.0), self.rng.range(-1.0, 1.0)) * r.com_offset;
            // Unchanged bodies keep the nominal inertia itself: rebuilding it from its COM would change
            // its last bits.
            let inertia = if scale == 1.0 && offset == Vec3::zeros() { y } else { Inertia::from_com(y.mass * scale, y.com() + offset, y.rot_com() * scale) };
            self.sim.set_inertia(i, inertia).map_err(|e| e.to_string())?;
        }
        let mut options = *self.sim.options();
        options.friction = self.rng.range(r.friction.0, r.friction.1);
        let strength = self.rng.range(r.motor_strength.0, r.motor_strength.1);
        let latency = if r.latency > 0 { (self.rng.next_u64() % (r.latency as u64 + 1)) as usize } else { 0 };
        self.lp.drives = match self.config.drive {
            Drive::Torque => Drives { strength, clamp: true, latency },
            // The motor boards' gains carry the strength (the loop keeps the nominal ones as its model).
            Drive::Position => {
                let nominal = SimOptions::default().actuators;
                options.actuators.kp = strength * nominal.kp;
                options.actuators.kd = strength * nominal.kd;
                Drives { strength: 1.0, clamp: true, latency }
            }
        };
        let noise = &self.config.noise;
        options.gyro_noise = noise.gyro;
        options.accelerometer_noise = noise.accelerometer;
        options.fsr_noise = noise.fsr;
        self.sim.set_options(options).map_err(|e| e.to_string())?;
        self.sim.seed(self.rng.next_u64());
        self.sim.reset_standing().map_err(|e| e.to_string())?;
        let q = self.sim.q().to_vec();
        // The loop restarted in place: its controller keeps the buffers it has sized.
        self.lp.restart(&self.sim, BalanceGains::default());
        self.com0 = center_of_mass(&self.nominal, &mut self.data, &q);
        let g = self.sim.options().gravity.norm();
        self.stepping = match self.config.stepping && self.config.task == TaskKind::Balance {
            true => {
                let params = SteppingParams { recentre: self.config.step_recentre, ..Default::default() };
                let plan = SteppingPlan::new(&self.nominal, &q, self.com0, g, Some(params)).map_err(|e| e.to_string())?;
                Some(Box::new(plan))
            }
            false => None,
        };
        self.task = match self.config.task {
            TaskKind::Balance => None,
            TaskKind::OneLeg => {
                let params = self.config.one_leg_task_params();
                let stepping = self.config.stepping.then_some(SteppingParams { recentre: self.config.step_recentre, ..Default::default() });
                Some(TaskPlan::new(&self.nominal, &q, self.com0, g, params, stepping).map_err(|e| e.to_string())?)
            }
        };
        self.next_push = if self.scripted.is_some() { f64::INFINITY } else { self.rng.range(self.config.pushes.interval.0, self.config.pushes.interval.1) };
        // A quiet episode at probability 1 − `push_probability`; no draw at 1, so the default's stream stays.
        if self.scripted.is_none() && self.config.pushes.probability < 1.0 && self.rng.uniform() >= self.config.pushes.probability {
            self.next_push = f64::INFINITY;
        }
        self.posture_residual.fill(0.0);
        self.steps = 0;
        self.done = false;
        self.last_action.iter_mut().for_each(|x| *x = 0.0);
        self.observe();
        Ok(&self.obs)
    }

    /// Replaces the rest of the episode's push schedule by `pushes` (scripted; the random pushes stop),
    /// mid-episode: what branches a copied episode into several push trials from one shared start.
    pub fn set_scripted_pushes(&mut self, pushes: Vec<ScriptedPush>) -> Result<(), String> {
        self.check_pushes(&pushes)?;
        self.scripted = Some(pushes);
        self.next_push = f64::INFINITY;
        Ok(())
    }

    fn check_pushes(&self, pushes: &[ScriptedPush]) -> Result<(), String> {
        for push in pushes {
            if !self.push_joints.iter().any(|(b, _)| *b == push.body) {
                push_joint(&self.nominal, &push.body).map_err(|e| format!("pushes: {}", e.message(&push.body)))?;
            }
            if !(push.time >= 0.0 && push.time.is_finite()) || !(push.duration > 0.0 && push.duration.is_finite()) || !push.impulse.iter().all(|x| x.is_finite()) {
                return Err(format!("push at {} s: time must be >= 0, duration > 0 and the impulse finite", push.time));
            }
        }
        Ok(())
    }

    /// The name ([`PHASE_NAMES`]) of the task's phase at time `t`.
    fn phase_name_at(&self, t: f64) -> &'static str {
        let phase = match &self.task {
            Some(task) => task.phase_at(t),
            None => self.lp.phase(),
        };
        PHASE_NAMES[phase.code() as usize]
    }

    /// Pushes due in `[t, t + dt)`.
    fn apply_pushes(&mut self, t: f64, dt: f64, out: &mut Vec<AppliedPush>) -> Result<(), String> {
        let mut due: Vec<AppliedPush> = Vec::new();
        if let Some(list) = &self.scripted {
            for p in list.iter().filter(|p| p.time >= t - 1e-12 && p.time < t + dt - 1e-12) {
                due.push(AppliedPush { time: p.time, body: p.body.clone(), impulse: p.impulse, duration: p.duration });
            }
        } else if t + 1e-12 >= self.next_push {
            let cfg = &self.config.pushes;
            let magnitude = self.rng.range(cfg.impulse.0, cfg.impulse.1);
            let angle = self.rng.range(0.0, std::f64::consts::TAU);
            let body = self.push_joints[(self.rng.next_u64() % self.push_joints.len() as u64) as usize].0.clone();
            self.next_push = t + self.rng.range(cfg.interval.0, cfg.interval.1);
            // Drawn in every phase, so that the pushes kept are those of the default configuration.
            let phase = self.phase_name_at(t);
            if cfg.phases.iter().any(|p| p == phase) {
                due.push(AppliedPush { time: t, body, impulse: [magnitude * angle.cos(), magnitude * angle.sin(), 0.0], duration: cfg.duration });
            }
        }
        for p in due {
            let joint = push_joint(&self.nominal, &p.body).map_err(|e| e.message(&p.body))?;
            self.sim.push(joint, Vec3::new(p.impulse[0], p.impulse[1], p.impulse[2]), p.duration).map_err(|e| e.to_string())?;
            out.push(p);
        }
        Ok(())
    }

    /// One control step (`substeps` simulator steps) with `action` in [−1, 1] (clipped).
    pub fn step(&mut self, action: &[f32]) -> Result<StepOutcome, String> {
        if action.len() != self.action_dim() {
            return Err(format!("action must have {} entries, got {}", self.action_dim(), action.len()));
        }
        if let Some(i) = action.iter().position(|x| !x.is_finite()) {
            return Err(format!("action[{i}] is not finite"));
        }
        if self.done {
            return Err("the episode has ended: call reset()".into());
        }
        self.action.clear();
        self.action.extend(action.iter().map(|x| (*x as f64).clamp(-1.0, 1.0)));
        // Outside `residual_phases` the action is taken as zero (the phase the observation shows: the last
        // tick's).
        let phase = PHASE_NAMES[self.lp.phase().code() as usize];
        if !self.config.residual_phases.iter().any(|p| p == phase) {
            self.action.fill(0.0);
        }
        let dt = self.config.sim_dt;
        let nu = self.nu();
        let scale = self.config.residual_scale;
        let mut out = StepOutcome::default();
        let mut effort = 0.0;
        // The residual: on the torques, on the position targets, or on the COG reference and the IK's
        // posture targets (an offset from the posture the controller holds).
        let mut com_residual = None;
        match self.config.residual {
            ResidualMode::Torque => {
                for ((r, l), a) in self.joint_residual.iter_mut().zip(self.lp.effort_limits()).zip(&self.action) {
                    *r = scale * l * a;
                }
            }
            ResidualMode::Target => {
                for (r, a) in self.joint_residual.iter_mut().zip(&self.action) {
                    *r = scale * TARGET_RANGE * a;
                }
            }
            ResidualMode::Cog => {
                for (i, &iq) in self.actuated_q.iter().enumerate() {
                    self.posture_residual[iq] = scale * 0.2 * self.action[3 + i];
                }
                com_residual = Some(Vec3::new(scale * 0.02 * self.action[0], scale * 0.02 * self.action[1], scale * 0.02 * self.action[2]));
            }
        }
        for _ in 0..self.config.substeps() {
            let t = self.lp.time();
            self.apply_pushes(t, dt, &mut out.pushes)?;
            let residual = match self.config.residual {
                ResidualMode::Torque => Residual { torque: Some(&self.joint_residual), ..Residual::default() },
                ResidualMode::Target => Residual { target: Some(&self.joint_residual), ..Residual::default() },
                ResidualMode::Cog => Residual { com: com_residual, posture: Some(&self.posture_residual), ..Residual::default() },
            };
            let result = match (&mut self.task, &mut self.stepping) {
                (Some(task), _) => self.lp.tick(&mut self.sim, task, &residual),
                (None, Some(plan)) => self.lp.tick(&mut self.sim, plan.as_mut(), &residual),
                (None, None) => self.lp.tick(&mut self.sim, &mut Stand { com: self.com0 }, &residual),
            };
            let limits = self.lp.effort_limits();
            let torques = match self.config.drive {
                Drive::Torque => self.lp.last_command(),
                Drive::Position => self.sim.drive_torques(),
            };
            for (tau, l) in torques.iter().zip(limits) {
                if tau.is_finite() {
                    // (a command that is not finite is a divergence, below: not a reward term)
                    effort += (tau / l).powi(2) / nu as f64;
                }
            }
            match result {
                Ok(()) => {}
                Err(TickError::Sim(SimError::Diverged { .. })) => {
                    out.diverged = true;
                    break;
                }
                Err(e) => return Err(e.to_string()),
            }
        }
        self.steps += 1;
        for (l, x) in self.last_action.iter_mut().zip(&self.action) {
            *l = *x as f32; // the action as applied (clipped)
        }
        self.evaluate(&mut out, effort);
        self.done = out.terminated || out.truncated;
        Ok(out)
    }

    /// Observation, reward terms and termination of the state reached (`effort`: the sum over the
    /// substeps of `mean((τ / τ_max)²)`; the residual term reads the last action).
    fn evaluate(&mut self, out: &mut StepOutcome, effort: f64) {
        self.observe();
        let (margin, cos_tilt, com) = self.support_and_tilt();
        out.failure = if out.diverged {
            Some(Failure::Diverged)
        } else if fallen_with_com(&self.sim, &self.sole_geoms, &com) {
            Some(Failure::Fallen)
        } else if self.swing_foot_down() {
            Some(Failure::LiftedSoleDown)
        } else {
            None
        };
        let fell = out.failure.is_some();
        let a = &self.action;
        out.terms = RewardTerms {
            alive: 1.0,
            com_margin: 0.5 * (margin / 0.02).clamp(-1.0, 1.0),
            upright: 0.5 * cos_tilt,
            effort: -0.01 * effort / self.config.substeps() as f64,
            residual: -0.1 * a.iter().map(|x| x * x).sum::<f64>() / a.len() as f64,
            fall: if fell { -10.0 } else { 0.0 },
        };
        out.reward = out.terms.total();
        out.terminated = fell;
        out.truncated = !fell && self.steps >= self.config.max_episode_steps;
        out.phase = PHASE_NAMES[self.lp.phase().code().min(6) as usize];
    }

    /// The force base's weight of the measured sole wrenches against the QR law's planned ones
    /// (`BalanceController::measured_weight`, the loop's `MEASURED_WRENCH_WEIGHT`), for experiments:
    /// `examples/force_base_probe.rs`.
    #[doc(hidden)]
    pub fn set_measured_wrench_weight(&mut self, w: f64) {
        self.lp.ctrl.measured_weight = w;
    }

    /// The observation, reward and termination of the current state without stepping (what a control
    /// step computes after its simulator steps, with zero effort and the last action): for benchmarks.
    #[doc(hidden)]
    pub fn observe_and_evaluate(&mut self) -> StepOutcome {
        if self.action.len() != self.action_dim() {
            self.action = vec![0.0; self.action_dim()];
        }
        let mut out = StepOutcome::default();
        self.evaluate(&mut out, 0.0);
        out
    }

    /// On one foot (the one-leg task's balance, and its lift from [`EnvConfig::lift_clear_after`] of the
    /// way on), the lifted sole bearing load: the task failed (the robot saved itself with a step, or
    /// never lifted the foot).
    fn swing_foot_down(&self) -> bool {
        let clear_after = self.config.lift_clear_after; // 1: never in the lift (as `-v2`, whatever the rounding)
        let stance = match self.lp.phase() {
            Phase::Balance(stance) => stance,
            Phase::Lift(stance) if clear_after < 1.0 && self.task.as_ref().is_some_and(|t| t.phase_progress(self.sim.time()) >= clear_after) => stance,
            _ => return false,
        };
        let swing = self.sole_geoms[stance.other().index()];
        self.sim.contacts().iter().any(|c| Some(c.contact.geometry) == swing && normal_load(c).is_some())
    }

    /// COG margin to the loaded contact polygon (m; −∞ with no support polygon), the trunk tilt's cosine
    /// and the COG (of the simulated robot).
    fn support_and_tilt(&mut self) -> (f64, f64, Vec3) {
        // The simulator's scratch holds the placements of q (the observation's sensor pass).
        let com = crate::algorithms::com::center_of_mass_from_placements(self.sim.model(), self.sim.data());
        self.support.from_contacts(self.sim.contacts());
        (self.support.margin([com.x, com.y]), trunk_cos_tilt(self.sim.q()), com)
    }

    /// What the robot senses, in the layout of [`NaoEnv::observation_names`].
    fn observe(&mut self) {
        let noise = &self.config.noise;
        let imu = self.sim.imu_and_fsr(&mut self.fsr).expect("the NAO has an IMU");
        let q = self.sim.q();
        let v = self.sim.v();
        let obs = &mut self.obs;
        obs.clear();
        obs.extend(imu.gyro.iter().map(|x| *x as f32));
        obs.extend(imu.accelerometer.iter().map(|x| *x as f32));
        // Gravity direction in the trunk frame (the NAO's inertial unit estimates its angles).
        let quat = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[6], q[3], q[4], q[5]));
        let g = quat.inverse() * Vec3::new(0.0, 0.0, -1.0);
        obs.extend(g.iter().map(|x| *x as f32));
        let q_meas = &mut self.q_meas;
        q_meas.copy_from_slice(q);
        for &iq in &self.actuated_q {
            q_meas[iq] += noise.encoder * self.rng.normal();
            obs.push(q_meas[iq] as f32);
        }
        for &k in self.sim.actuated_dofs() {
            obs.push((v[k] + noise.encoder_velocity * self.rng.normal()) as f32);
        }
        obs.extend(self.fsr.iter().map(|x| *x as f32));
        obs.extend(self.lp.active().iter().map(|a| if *a { 1.0 } else { 0.0 }));
        let code = self.lp.phase().code() as usize;
        obs.extend((0..PHASE_NAMES.len()).map(|i| if i == code { 1.0 } else { 0.0 }));
        let progress = self.task.as_ref().map_or(0.0, |task| task.phase_progress(self.sim.time()));
        obs.push(progress as f32);
        // COG and its target relative to the soles' midpoint, from the nominal kinematics at the measured
        // joints (the base position cancels).
        let com = center_of_mass(&self.nominal, &mut self.data, q_meas);
        let sole = |k: usize| {
            let f = &self.nominal.frames[self.soles[k]];
            self.data.o_m_i[f.parent_joint].compose(&f.placement).trans
        };
        let mid = (sole(0) + sole(1)) * 0.5;
        obs.extend((com - mid).iter().map(|x| *x as f32));
        let target = match &self.task {
            Some(task) => match self.lp.phase().single_support() {
                Some(s) => task.stance_com(s),
                None => task.stand_com().unwrap_or(self.com0),
            },
            // Standing with the stepping law: its standing target, which a step moves (-v2: the first).
            None => match &self.stepping {
                Some(plan) if self.config.observe_step_target => plan.law.stand_com,
                _ => self.com0,
            },
        };
        obs.extend((target - mid).iter().map(|x| *x as f32));
        obs.extend(self.last_action.iter().copied());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{BalanceController, BalanceTargets, ContactSet, ControlInputs};
    use crate::envs::{PushConfig, VecEnv};
    use crate::spec;
    use crate::envs::config::LIFT_CLEAR_AFTER;
    use crate::tasks::{BalanceTask, Side};
    use crate::model::nao::nao;

    /// `steps` random control steps (resetting at each episode's end): the bits of every observation, reward
    /// and simulator state `q`, `v` along the way, and whether they were all finite.
    fn run(env: &mut NaoEnv, steps: usize, seed: u64) -> (Vec<u64>, bool) {
        let mut rng = Rng::new(seed);
        let (mut trace, mut finite) = (Vec::new(), true);
        for _ in 0..steps {
            let a: Vec<f32> = (0..env.action_dim()).map(|_| rng.range(-1.0, 1.0) as f32).collect();
            let out = env.step(&a).unwrap();
            trace.extend(env.observation().iter().map(|x| x.to_bits() as u64));
            trace.push(out.reward.to_bits());
            trace.extend(env.sim().q().iter().chain(env.sim().v()).map(|x| x.to_bits()));
            finite &= out.reward.is_finite() && env.observation().iter().all(|x| x.is_finite())
                && env.sim().q().iter().chain(env.sim().v()).all(|x| x.is_finite());
            if out.terminated || out.truncated {
                env.reset(None, None).unwrap();
            }
        }
        (trace, finite)
    }

    #[test]
    fn push_probability_leaves_that_share_of_episodes_pushed_and_the_rest_quiet() {
        // Frequent light pushes (every 0.05–0.1 s) over the first 0.2 s of 40 seeded episodes: an episode
        // is pushed or quiet as a whole, about `push_probability` of them pushed (binomial, 40 draws: the
        // bounds are > 3 standard deviations wide), the same episodes for the same seeds, and the default
        // pushes every episode.
        let pushed = |probability: f64| {
            let base = EnvConfig::balance();
            let config = EnvConfig { pushes: PushConfig { impulse: (0.05, 0.1), interval: (0.05, 0.1), probability, ..base.pushes.clone() }, ..base };
            let mut env = NaoEnv::new(config).unwrap();
            let zero = vec![0.0f32; env.action_dim()];
            (0..40u64)
                .map(|seed| {
                    env.reset(Some(seed), None).unwrap();
                    (0..20).map(|_| env.step(&zero).unwrap().pushes.len()).sum::<usize>()
                })
                .collect::<Vec<_>>()
        };
        let half = pushed(0.5);
        let count = half.iter().filter(|n| **n > 0).count();
        assert!((10..=30).contains(&count), "{count} of 40 pushed: {half:?}");
        assert!(half.iter().all(|n| *n == 0 || *n >= 2), "an episode pushed only in part: {half:?}");
        assert_eq!(pushed(0.5), half);
        assert!(pushed(0.0).iter().all(|n| *n == 0));
        assert!(pushed(1.0).iter().all(|n| *n >= 2));
        assert_eq!(EnvConfig::balance().pushes.probability, 1.0);
    }

    #[test]
    fn set_random_pushes_takes_effect_at_the_next_push_and_checks_its_keywords() {
        // Pushes of exactly 0.05 N·s every 0.05 s; after 10 control steps the range is set to exactly
        // 0.1 N·s: the next push drawn has the new magnitude, the interval after it the new one.
        let base = EnvConfig::balance();
        let config = EnvConfig { pushes: PushConfig { impulse: (0.05, 0.05), interval: (0.05, 0.05), ..base.pushes.clone() }, ..base };
        let mut env = NaoEnv::new(config.clone()).unwrap();
        let zero = vec![0.0f32; env.action_dim()];
        let run = |env: &mut NaoEnv, steps: usize| {
            let mut out = Vec::new();
            for _ in 0..steps {
                for p in env.step(&zero).unwrap().pushes {
                    out.push((p.time, (p.impulse[0].powi(2) + p.impulse[1].powi(2)).sqrt()));
                }
            }
            out
        };
        env.reset(Some(3), None).unwrap();
        let before = run(&mut env, 10);
        assert!(!before.is_empty() && before.iter().all(|(_, m)| (m - 0.05).abs() < 1e-12), "{before:?}");
        let k = RandomPushKwargs { push_impulse: Some((0.1, 0.1)), push_interval: Some((0.08, 0.08)), ..Default::default() };
        env.set_random_pushes(&k).unwrap();
        assert_eq!((env.config.pushes.impulse, env.config.pushes.interval), ((0.1, 0.1), (0.08, 0.08)));
        let after = run(&mut env, 30);
        assert!(after.len() >= 2 && after.iter().all(|(_, m)| (m - 0.1).abs() < 1e-12), "{after:?}");
        // The push due when the interval was 0.05 s, then 0.08 s between the next ones.
        assert!(after.windows(2).all(|w| (w[1].0 - w[0].0 - 0.08).abs() < 1e-9), "{after:?}");
        // Bad values: an error naming the keyword, the env unchanged; other keys are not this call's.
        let pushes = env.config.pushes.clone();
        let bad = RandomPushKwargs { push_impulse: Some((2.0, 1.0)), ..Default::default() };
        assert_eq!(env.set_random_pushes(&bad).unwrap_err().keyword, "push_impulse");
        let bad = RandomPushKwargs { push_probability: Some(1.5), ..Default::default() };
        assert_eq!(env.set_random_pushes(&bad).unwrap_err().keyword, "push_probability");
        assert_eq!(env.config.pushes, pushes);
        assert_eq!(spec::field_names::<RandomPushKwargs>(), ["push_impulse", "push_interval", "push_probability"]);
        // Setting the values it has changes nothing: the trajectory is the untouched env's, bit for bit.
        let trace = |set: bool| {
            let mut env = NaoEnv::new(config.clone()).unwrap();
            env.reset(Some(4), None).unwrap();
            if set {
                let same = RandomPushKwargs { push_impulse: Some((0.05, 0.05)), push_interval: Some((0.05, 0.05)), push_probability: Some(1.0) };
                env.set_random_pushes(&same).unwrap();
            }
            run(&mut env, 5);
            env.observation().iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        };
        assert_eq!(trace(true), trace(false));
    }

    #[test]
    fn a_vector_env_sets_the_random_pushes_of_every_sub_env_or_of_none() {
        let mut venv = VecEnv::new(EnvConfig::balance(), 3, 1).unwrap();
        let k = RandomPushKwargs { push_impulse: Some((0.5, 0.7)), push_probability: Some(0.25), ..Default::default() };
        venv.set_random_pushes(&k).unwrap();
        let interval = EnvConfig::balance().pushes.interval;
        assert!(venv.envs.iter().all(|e| e.config.pushes.impulse == (0.5, 0.7) && e.config.pushes.probability == 0.25
            && e.config.pushes.interval == interval));
        let bad = RandomPushKwargs { push_interval: Some((0.0, 1.0)), ..Default::default() };
        assert_eq!(venv.set_random_pushes(&bad).unwrap_err().keyword, "push_interval");
        assert!(venv.envs.iter().all(|e| e.config.pushes.impulse == (0.5, 0.7) && e.config.pushes.interval == interval));
    }

    #[test]
    fn push_phases_drop_the_random_pushes_of_other_phases_and_keep_the_rest() {
        // Light, frequent pushes (no fall) through the one-leg task's shift, lift and balance: with the lift
        // left out, the pushes are the default's outside the lift, the same times and impulses.
        let pushes = |phases: Vec<String>| {
            let base = EnvConfig::one_leg();
            let config = EnvConfig { pushes: PushConfig { impulse: (0.05, 0.1), interval: (0.2, 0.4), phases, ..base.pushes.clone() }, ..base };
            let mut env = NaoEnv::new(config).unwrap();
            env.reset(Some(5), None).unwrap();
            let zero = vec![0.0f32; env.action_dim()];
            let mut applied = Vec::new();
            for _ in 0..650 {
                let out = env.step(&zero).unwrap();
                assert!(!out.terminated, "{:?}", out.failure);
                for p in out.pushes {
                    let phase = PHASE_NAMES[env.task.as_ref().unwrap().phase_at(p.time).code() as usize];
                    applied.push((p.time.to_bits(), p.impulse.map(f64::to_bits), phase));
                }
            }
            applied
        };
        let all = pushes(PHASE_NAMES.iter().map(|p| p.to_string()).collect());
        let no_lift = pushes(PHASE_NAMES.iter().filter(|p| **p != "lift").map(|p| p.to_string()).collect());
        for phase in ["shift", "lift", "balance"] {
            assert!(all.iter().any(|p| p.2 == phase), "no push in the {phase}: {all:?}");
        }
        let expected: Vec<_> = all.iter().filter(|p| p.2 != "lift").cloned().collect();
        assert_eq!(no_lift, expected);
        let only_balance = pushes(vec!["balance".into()]);
        assert_eq!(only_balance, all.iter().filter(|p| p.2 == "balance").cloned().collect::<Vec<_>>());
    }

    #[test]
    fn residual_phases_zero_the_action_outside_the_phases_named() {
        // The one-leg task through its lift into the balance, the same constant action every step: with
        // `residual_phases = ["balance"]` the run is, bit for bit, the default env's run fed zeros until the
        // balance begins and the action from then on, and it differs from the default env fed the action
        // throughout.
        let env_with = |phases: Vec<String>| {
            let base = EnvConfig::one_leg();
            let mut env = NaoEnv::new(EnvConfig { residual_phases: phases, ..base }).unwrap();
            env.reset(Some(3), None).unwrap();
            env
        };
        let all: Vec<String> = PHASE_NAMES.iter().map(|p| p.to_string()).collect();
        let (mut gated, mut fed, mut ungated) = (env_with(vec!["balance".into()]), env_with(all.clone()), env_with(all));
        let a = vec![0.2f32; gated.action_dim()];
        let zero = vec![0.0f32; gated.action_dim()];
        let (mut in_balance, mut differed_before) = (0, false);
        for _ in 0..460 {
            let balance = PHASE_NAMES[gated.lp.phase().code() as usize] == "balance";
            let g = gated.step(&a).unwrap();
            let f = fed.step(if balance { &a } else { &zero }).unwrap();
            let u = ungated.step(&a).unwrap();
            assert!(!g.terminated && !f.terminated, "{:?} {:?}", g.failure, f.failure);
            assert_eq!(g.reward.to_bits(), f.reward.to_bits());
            assert_eq!(gated.observation(), fed.observation());
            in_balance += balance as usize;
            differed_before |= !balance && gated.observation() != ungated.observation();
            if u.terminated {
                break;
            }
        }
        assert!(in_balance > 20, "the run reached the balance for {in_balance} steps");
        assert!(differed_before, "the action changed nothing before the balance");
        // The observation's last action is the action as applied: zero outside the phases named.
        let mut gated = env_with(vec!["balance".into()]);
        gated.step(&a).unwrap();
        let n = gated.action_dim();
        let obs = gated.observation();
        assert!(obs[obs.len() - n..].iter().all(|x| *x == 0.0), "{:?}", &obs[obs.len() - n..]);
    }

    #[test]
    fn push_and_residual_phases_are_validated_with_their_keyword() {
        for (phases, message) in [(vec![], " must name at least one phase"), (vec!["lift".to_string(), "lfit".into()], ": unknown phase 'lfit'")] {
            let base = EnvConfig::one_leg();
            let config = EnvConfig { pushes: PushConfig { phases: phases.clone(), ..base.pushes.clone() }, ..base.clone() };
            let err = NaoEnv::new(config).unwrap_err();
            assert!(err.starts_with(&format!("push_phases{message}")), "{err}");
            let err = NaoEnv::new(EnvConfig { residual_phases: phases, ..base }).unwrap_err();
            assert!(err.starts_with(&format!("residual_phases{message}")), "{err}");
        }
    }

    #[test]
    fn a_push_body_is_refused_in_the_same_words_by_the_config_a_reset_and_a_push_set_mid_episode() {
        let fixed = "push body 'universe' is fixed to the world and cannot be pushed";
        let unknown = "unknown push body 'tail' (a link or frame of the NAO, e.g. 'torso', 'Head', 'LTibia')";
        let base = EnvConfig::balance();
        for (body, text) in [("universe", fixed), ("tail", unknown)] {
            let config = EnvConfig { pushes: PushConfig { bodies: vec![body.to_string()], ..base.pushes.clone() }, ..base.clone() };
            assert_eq!(NaoEnv::new(config).unwrap_err(), format!("push_bodies: {text}"));
            let mut env = NaoEnv::new(base.clone()).unwrap();
            let push = ScriptedPush { time: 0.5, body: body.to_string(), impulse: [1.0, 0.0, 0.0], duration: 0.1 };
            assert_eq!(env.reset(Some(0), Some(vec![push.clone()])).unwrap_err(), format!("pushes: {text}"));
            env.reset(Some(0), None).unwrap();
            assert_eq!(env.set_scripted_pushes(vec![push]).unwrap_err(), format!("pushes: {text}"));
        }
    }

    fn position(config: EnvConfig) -> EnvConfig {
        EnvConfig { drive: Drive::Position, residual: ResidualMode::Target, ..config }
    }

    #[test]
    fn seeded_episodes_repeat_bit_for_bit_and_stay_finite() {
        for config in [EnvConfig::balance(), EnvConfig::one_leg(), position(EnvConfig::balance()), position(EnvConfig::one_leg())] {
            let mut a = NaoEnv::new(config.clone()).unwrap();
            let mut b = NaoEnv::new(config).unwrap();
            a.reset(Some(7), None).unwrap();
            b.reset(Some(7), None).unwrap();
            let ((ta, finite), (tb, _)) = (run(&mut a, 150, 1), run(&mut b, 150, 1));
            assert!(ta == tb, "the same seed and actions, another trajectory (observations, rewards, q, v)");
            assert!(finite);
            assert_eq!(a.observation().len(), a.observation_names().len());
        }
    }

    #[test]
    fn the_ik_tape_replays_later_episodes_bit_for_bit() {
        // Each env against a copy with its controller's IK tape off, over several episodes (truncated at
        // 2 s, and falls), with random actions and the default randomisation and pushes.
        let short = |c: EnvConfig| EnvConfig { max_episode_steps: 200, ..c };
        let pose_ff = EnvConfig { base: BaseLaw::Pose, pose_feedforward: true, residual_scale: 0.2, ..position(EnvConfig::balance()) };
        let force = EnvConfig { base: BaseLaw::Force, ..EnvConfig::one_leg() };
        for config in [EnvConfig::one_leg(), EnvConfig::balance(), position(EnvConfig::one_leg()), pose_ff, force] {
            let mut taped = NaoEnv::new(short(config.clone())).unwrap();
            let mut live = NaoEnv::new(short(config)).unwrap();
            live.lp.ctrl.set_ik_tape(0);
            taped.reset(Some(3), None).unwrap();
            live.reset(Some(3), None).unwrap();
            let ((a, _), (b, _)) = (run(&mut taped, 500, 2), run(&mut live, 500, 2));
            assert!(a == b, "the taped env's trajectory differs (observations, rewards, q, v at every step)");
            assert!(taped.lp.ctrl.ik_tape().replayed() > 0 && live.lp.ctrl.ik_tape().replayed() == 0);
        }
        // The COG residual moves the IK: no tape.
        let cog = NaoEnv::new(EnvConfig { residual: ResidualMode::Cog, ..EnvConfig::one_leg() }).unwrap();
        assert!(!cog.lp.ctrl.ik_tape().is_on());
    }

    #[test]
    fn with_stepping_the_ik_tape_replays_until_a_step_and_the_env_is_bit_for_bit_the_live_one() {
        // The stepping law re-anchors the IK when a step starts: the tape sees the IK moved and steps it
        // live until the next reset. NaoBalance with the stepping residuals' training pushes (1.5-4.5 N·s
        // every 1.5-3 s), 3 s episodes, random actions: steps taken in some episodes, replays in others,
        // the same trajectory as the env with its tape off, bit for bit.
        let pushes = PushConfig { impulse: (1.5, 4.5), interval: (1.5, 3.0), ..EnvConfig::balance().pushes };
        let balance = EnvConfig { stepping: true, pushes, max_episode_steps: 300, ..EnvConfig::balance() };
        let one_leg = EnvConfig { stepping: true, max_episode_steps: 300, ..EnvConfig::one_leg() };
        // The trajectory's bits, and how many episodes took a step.
        let trace = |env: &mut NaoEnv| {
            env.reset(Some(3), None).unwrap();
            let mut rng = Rng::new(2);
            let (mut bits, mut stepped) = (Vec::new(), 0);
            for _ in 0..1500 {
                let a: Vec<f32> = (0..env.action_dim()).map(|_| 0.3 * rng.range(-1.0, 1.0) as f32).collect();
                let out = env.step(&a).unwrap();
                bits.extend(env.observation().iter().map(|x| x.to_bits()));
                if out.terminated || out.truncated {
                    stepped += !env.stepping_plan().unwrap().law.steps.is_empty() as usize;
                    env.reset(None, None).unwrap();
                }
            }
            (bits, stepped)
        };
        for config in [balance, one_leg] {
            let task = config.task;
            let mut taped = NaoEnv::new(config.clone()).unwrap();
            let mut live = NaoEnv::new(config).unwrap();
            assert!(taped.lp.ctrl.ik_tape().is_on());
            live.lp.ctrl.set_ik_tape(0);
            let (a, stepped) = trace(&mut taped);
            let (b, _) = trace(&mut live);
            assert!(a == b, "{task:?}: the taped env's trajectory differs");
            assert!(taped.sim().q().iter().zip(live.sim().q()).all(|(x, y)| x.to_bits() == y.to_bits()));
            assert!(taped.lp.ctrl.ik_tape().replayed() > 0, "{task:?}: nothing replayed");
            eprintln!("{task:?}: {stepped} episodes stepped, {} ticks replayed", taped.lp.ctrl.ik_tape().replayed());
            if task == TaskKind::Balance {
                assert!(stepped > 0, "no episode stepped");
            }
        }
    }

    /// Every randomization off and no noise: the simulated robot is the nominal one.
    fn nominal(config: EnvConfig) -> EnvConfig {
        use crate::envs::{Randomization, SensorNoise};
        let friction = SimOptions::default().friction;
        EnvConfig {
            randomization: Randomization { mass: 0.0, com_offset: 0.0, friction: (friction, friction), motor_strength: (1.0, 1.0), latency: 0 },
            noise: SensorNoise { gyro: 0.0, accelerometer: 0.0, encoder: 0.0, encoder_velocity: 0.0, fsr: 0.0 },
            ..config
        }
    }

    #[test]
    fn with_randomization_off_the_simulated_robot_is_the_nominal_one_bit_for_bit() {
        let mut env = NaoEnv::new(nominal(EnvConfig::balance())).unwrap();
        env.reset(Some(4), Some(vec![])).unwrap();
        let model = nao();
        for (i, (a, b)) in env.sim().model().inertias.iter().zip(&model.inertias).enumerate() {
            assert!(a.mass.to_bits() == b.mass.to_bits() && a.h == b.h && a.rot_com() == b.rot_com(), "body {i}: {a:?} vs {b:?}");
        }
        assert_eq!(env.sim().options().friction.to_bits(), SimOptions::default().friction.to_bits());
    }

    /// `NaoOneLeg-v3`: the lecture's low lift (≈ 1.5 cm) and stance arm.
    fn one_leg_v3() -> EnvConfig {
        EnvConfig { lift_knee: 0.7, lift_roll: 0.0, arm_abduction: 0.9, ..EnvConfig::one_leg() }
    }

    #[test]
    fn with_zero_residual_the_env_is_the_analytic_controller_and_stands() {
        // The env (residual_scale = 0, nominal robot, no noise, no pushes) against the balance controller
        // and the simulator driven by hand: the same trajectory, bit for bit.
        for config in [EnvConfig::balance(), EnvConfig::one_leg(), one_leg_v3()] {
            let config = nominal(EnvConfig { residual_scale: 0.0, max_episode_steps: 600, ..config });
            let mut env = NaoEnv::new(config.clone()).unwrap();
            env.reset(Some(3), Some(vec![])).unwrap();
            let mut sim = Sim::new(nao(), SimOptions { dt: config.sim_dt, ..SimOptions::default() }).unwrap();
            sim.reset_standing().unwrap();
            let model = nao();
            let q0 = sim.q().to_vec();
            let mut ctrl = BalanceController::new(model.clone(), ContactSet::nao_feet(&model).unwrap(), &q0, BalanceGains::default());
            let com0 = center_of_mass(&model, &mut Data::new(&model), &q0);
            let mut task = match config.task {
                TaskKind::Balance => None,
                TaskKind::OneLeg => Some(BalanceTask::new(&model, &q0, config.one_leg_task_params()).unwrap()),
            };
            let limits: Vec<f64> = sim.actuated_dofs().iter().map(|&k| model.effort_limit[k]).collect();
            let zero = vec![0.0f32; env.action_dim()];
            for step in 0..500 {
                let out = env.step(&zero).unwrap();
                assert!(!out.terminated, "fell standing still at step {step}");
                for _ in 0..config.substeps() {
                    let (targets, flags) = match &mut task {
                        None => (BalanceTargets { com: com0, ..Default::default() }, [true, true]),
                        Some(task) => {
                            let (_, targets, flags) = task.targets(&model, sim.time(), &ctrl.ik.q_des);
                            (targets, flags)
                        }
                    };
                    let inputs = ControlInputs::new(&targets, &flags, config.sim_dt);
                    let tau: Vec<f64> = ctrl.compute(sim.q(), sim.v(), &inputs).unwrap().tau.iter().zip(&limits).map(|(t, l)| t.clamp(-l, *l)).collect();
                    sim.step(&tau).unwrap();
                }
                let same = env.sim().q().iter().chain(env.sim().v()).zip(sim.q().iter().chain(sim.v())).all(|(a, b)| a.to_bits() == b.to_bits());
                assert!(same, "{:?} at step {step}: the env left the hand-driven trajectory", config.task);
            }
        }
    }

    /// The COG residual's posture offset is applied on top of the posture the controller holds, also
    /// after a contact switch (the lift), where the controller takes the IK's configuration as its posture.
    #[test]
    fn the_cog_residual_posture_offset_is_applied_on_the_held_posture_across_a_contact_switch() {
        // One simulator step per control step, so the configuration the switch holds is observable.
        let config = EnvConfig { residual: ResidualMode::Cog, control_hz: 1000.0, max_episode_steps: 10_000, ..nominal(EnvConfig::one_leg()) };
        let mut env = NaoEnv::new(config.clone()).unwrap();
        env.reset(Some(5), Some(vec![])).unwrap();
        let dim = env.action_dim();
        let action = |x: f32| -> Vec<f32> { (0..dim).map(|i| if i < 3 { 0.0 } else { x }).collect() };
        let offset = |x: f32| config.residual_scale * 0.2 * (x as f64);
        let actuated = env.actuated_q.clone();
        let mut held: Option<Vec<f64>> = None;
        let mut checked = 0;
        for step in 0..3500 {
            // Before the lift one value, after it another: an offset changed after the switch too.
            let x = if step < 2600 { 0.5 } else { -0.3 };
            let before = env.lp.ctrl.ik.q_des.clone();
            let flags = env.lp.active();
            let out = env.step(&action(x)).unwrap();
            assert!(!out.terminated, "fell at step {step}");
            if env.lp.active() != flags {
                held = Some(before);
            }
            if let Some(h) = &held {
                let posture = &env.lp.ctrl.ik.posture;
                for &iq in &actuated {
                    let want = h[iq] + offset(x);
                    assert!(posture[iq] == want, "step {step}, q[{iq}]: posture {} != held {} + offset {}", posture[iq], h[iq], offset(x));
                }
                checked += 1;
            }
        }
        assert!(checked > 500, "no contact switch seen");
    }

    #[test]
    fn the_vector_env_equals_single_envs_seeded_in_sequence() {
        let config = EnvConfig::balance();
        let mut vec = VecEnv::new(config.clone(), 3, 2).unwrap();
        vec.reset(Some(10)).unwrap();
        let mut singles: Vec<NaoEnv> = (0..3).map(|i| {
            let mut e = NaoEnv::new(config.clone()).unwrap();
            e.reset(Some(10 + i), None).unwrap();
            e
        }).collect();
        let dim = singles[0].action_dim();
        let mut rng = Rng::new(4);
        let mut obs = Vec::new();
        for _ in 0..40 {
            let actions: Vec<f32> = (0..3 * dim).map(|_| rng.range(-1.0, 1.0) as f32).collect();
            vec.step(&actions).unwrap();
            vec.observations(&mut obs);
            for (i, e) in singles.iter_mut().enumerate() {
                e.step(&actions[i * dim..(i + 1) * dim]).unwrap();
                assert_eq!(e.observation(), &obs[i * e.observation().len()..(i + 1) * e.observation().len()]);
            }
        }
    }

    /// With position drives the action moves the targets the law commands by `residual_scale` × 0.5 rad
    /// at |a| = 1, and the pose base commands the standing pose plus that offset.
    #[test]
    fn the_target_residual_offsets_the_law_targets_in_rad() {
        for base in [BaseLaw::Qr, BaseLaw::Pose] {
            let config = EnvConfig { base, residual_scale: 0.1, ..nominal(position(EnvConfig::one_leg())) };
            let (mut a, mut b) = (NaoEnv::new(config.clone()).unwrap(), NaoEnv::new(config).unwrap());
            a.reset(Some(2), Some(vec![])).unwrap();
            b.reset(Some(2), Some(vec![])).unwrap();
            let standing = a.sim().targets().to_vec();
            let action: Vec<f32> = (0..a.action_dim()).map(|i| [0.5, -0.25, 0.0, 1.0][i % 4]).collect();
            a.step(&vec![0.0; a.action_dim()]).unwrap();
            b.step(&action).unwrap();
            for i in 0..a.nu() {
                let want = 0.1 * TARGET_RANGE * action[i] as f64;
                let got = b.sim().targets()[i] - a.sim().targets()[i];
                assert!((got - want).abs() < 1e-12, "{base:?}, actuator {i}: offset {got}, want {want}");
                if base == BaseLaw::Pose {
                    assert!((a.sim().targets()[i] - standing[i]).abs() < 1e-12);
                }
            }
        }
    }

    /// The force base (`base="force"`) stands on default-randomised robots with the zero action and no
    /// push, on two feet and through the one-leg task's lift, with the measured wrenches weighted against
    /// the QR law's planned ones; with the measured wrenches alone the same robots fall (seeds that fell
    /// within 1.4 s on two feet and at the lift on one leg).
    #[test]
    fn the_force_base_stands_on_randomised_robots() {
        for (config, seeds, steps) in [(EnvConfig::balance(), [1u64, 4, 6], 300), (EnvConfig::one_leg(), [0, 1, 2], 450)] {
            let mut env = NaoEnv::new(EnvConfig { base: BaseLaw::Force, ..config }).unwrap();
            let zero = vec![0.0f32; env.action_dim()];
            for weight in [0.5, 1.0] {
                for &seed in &seeds {
                    env.reset(Some(seed), Some(vec![])).unwrap();
                    env.set_measured_wrench_weight(weight);
                    let fell = (0..steps).any(|_| env.step(&zero).unwrap().terminated);
                    assert_eq!(fell, weight == 1.0, "seed {seed}, measured wrench weight {weight}: fell {fell}");
                }
            }
        }
    }

    /// The pose base follows the one-leg task's plan with no feedback. Its capped drives sag under the
    /// weight (the base sinks ≈ 2 cm), so without the plan's feed-forward the lifted sole still bears
    /// load half-way through the lift and the episode ends there (the task failed; with `-v2`'s
    /// `lift_clear_after = 1`, when the one-foot balance starts); with it the zero action lifts the foot
    /// and the robot is still up when the balance starts. On 4 default-randomised robots, no pushes.
    #[test]
    fn the_pose_feedforward_lets_the_zero_action_lift_the_foot() {
        let start = 401; // the control step after the one-foot balance begins (0.5 + 2 + 1.5 s)
        for (ff, clear_after, ends) in [(false, LIFT_CLEAR_AFTER, 325), (false, 1.0, start), (true, LIFT_CLEAR_AFTER, 0)] {
            // NaoOneLeg-v3's low lift, which the sagging drives do not clear (v4's high lift they do).
            let config = EnvConfig { base: BaseLaw::Pose, residual_scale: 1.0, pose_feedforward: ff, lift_clear_after: clear_after, ..position(one_leg_v3()) };
            let mut env = NaoEnv::new(config).unwrap();
            for seed in 0..4 {
                env.reset(Some(seed), Some(vec![])).unwrap();
                let zero = vec![0.0f32; env.action_dim()];
                let mut ended = None;
                for step in 1..=start + 20 {
                    if env.step(&zero).unwrap().terminated {
                        ended = Some(step);
                        break;
                    }
                }
                if ff {
                    assert_eq!(ended, None, "seed {seed}: with the feed-forward the robot fell or kept the foot down");
                } else {
                    assert_eq!(ended, Some(ends), "seed {seed}: without the feed-forward the sole should still be loaded (lift_clear_after {clear_after})");
                }
            }
        }
    }
    /// A policy can keep the lifted sole on the ground through the lift as a third support: here the
    /// right ankle pitch's residual at its limit through the lift (2.5–4 s), zero from the balance on, and
    /// the sole's corner bears load through the lift's second half. `lift_clear_after = 1` (`-v2`) lets it
    /// through, the foot coming up in time for the balance; `-v3`'s 0.5 ends the episode as failed half-way
    /// through the lift (3.25 s). The zero action (the law) lifts the foot and completes under both.
    #[test]
    fn the_lifted_sole_must_be_clear_from_half_way_through_the_lift() {
        let ankle = {
            let env = NaoEnv::new(EnvConfig::one_leg()).unwrap();
            let m = env.sim.model();
            let dof = m.joints[m.joint_id("RAnklePitch").unwrap()].idx_v;
            env.sim.actuated_dofs().iter().position(|&k| k == dof).unwrap()
        };
        for clear_after in [1.0, LIFT_CLEAR_AFTER] {
            for exploit in [false, true] {
                // NaoOneLeg-v3's low lift, whose sole the held ankle keeps on the ground (v4's rises clear).
                let config = EnvConfig { residual_scale: 0.3, lift_clear_after: clear_after, ..one_leg_v3() };
                let mut env = NaoEnv::new(config).unwrap();
                env.reset(Some(0), Some(vec![])).unwrap();
                let swing = env.sole_geoms[1];
                let mut action = vec![0.0f32; env.action_dim()];
                let (mut ended, mut loaded_late_in_lift) = (None, 0);
                for step in 1..=600 {
                    let t = env.sim.time();
                    action[ankle] = if exploit && (2.5..4.0).contains(&t) { 1.0 } else { 0.0 };
                    let out = env.step(&action).unwrap();
                    let loaded = env.sim.contacts().iter().any(|c| Some(c.contact.geometry) == swing && normal_load(c).is_some());
                    if out.phase == "lift" && env.sim.time() > 3.3 && loaded {
                        loaded_late_in_lift += 1;
                    }
                    if out.terminated {
                        ended = Some((step, out.phase));
                        assert_eq!(out.failure, Some(Failure::LiftedSoleDown), "ended by the lifted sole, not a fall");
                        break;
                    }
                    assert_eq!(out.failure, None);
                }
                match (exploit, clear_after == 1.0) {
                    (false, _) => assert_eq!(ended, None, "the law alone should complete (lift_clear_after {clear_after})"),
                    (true, true) => {
                        assert_eq!(ended, None, "-v2 lets the sole stay down through the lift");
                        assert!(loaded_late_in_lift > 30, "the sole should bear load late in the lift: {loaded_late_in_lift} control steps");
                    }
                    (true, false) => assert_eq!(ended, Some((325, "lift")), "-v3 fails the lift half-way through"),
                }
            }
        }
    }

    /// `NaoOneLeg` on the nominal robot, zero residual, with one torso push (N·s at `degrees`, at `time`
    /// s), for 10 s or to the end: the failure, the control steps in the one-foot balance, the env.
    fn one_leg_pushed(stepping: bool, impulse: f64, degrees: f64, time: f64) -> (Option<Failure>, usize, NaoEnv) {
        let config = EnvConfig { residual_scale: 0.0, stepping, ..nominal(EnvConfig::one_leg()) };
        let mut env = NaoEnv::new(config).unwrap();
        let a = degrees.to_radians();
        let push = ScriptedPush { time, body: "torso".into(), impulse: [impulse * a.cos(), impulse * a.sin(), 0.0], duration: 0.1 };
        env.reset(Some(0), Some(vec![push])).unwrap();
        let zero = vec![0.0f32; env.action_dim()];
        let mut balance = 0;
        for _ in 0..1000 {
            let out = env.step(&zero).unwrap();
            balance += (out.phase == "balance") as usize;
            if out.terminated {
                return (out.failure, balance, env);
            }
        }
        (None, balance, env)
    }

    #[test]
    fn one_leg_stepping_survives_a_push_in_the_pause_with_a_step_and_the_task_starts_over() {
        // 2.4 N·s backward at 0.2 s (both soles down, before the shift) fells the no-step law; the stepping
        // law steps the left sole back, settles, and the task starts over from where the feet are: its
        // pause, shift and lift again, into the one-foot balance, which holds to the end (10 s).
        let (failure, _, _) = one_leg_pushed(false, 2.4, 180.0, 0.2);
        assert_eq!(failure, Some(Failure::Fallen));
        let (failure, balance, env) = one_leg_pushed(true, 2.4, 180.0, 0.2);
        assert_eq!(failure, None);
        let plan = env.task.as_ref().unwrap();
        let steps = &plan.stepping.as_ref().unwrap().law.steps;
        assert_eq!((steps.len(), plan.restarts), (1, 1), "{steps:?}");
        let step = steps[0];
        let (landed, touchdown) = (step.landed.unwrap(), step.touchdown_time.unwrap());
        // The left sole, 3 cm or more behind where it stood (its force-sensor centre, the first task's
        // stance target, against the restarted task's).
        let (_, _, unpushed) = one_leg_pushed(true, 0.0, 0.0, 0.2);
        let before = unpushed.task.as_ref().unwrap().stance_com(Side::Left);
        let after = plan.task.stance_com(Side::Left);
        assert!(step.swing == 0 && before.x - after.x > 0.03, "{step:?}: {before:?} -> {after:?}");
        // The task started over once the COG came to rest after the touchdown and again after the law's
        // recentre (a settle time each at least), and reached the balance a whole task-start (pause, shift,
        // lift: 4 s) later.
        assert!(plan.origin >= touchdown + 2.0 * plan.stepping.as_ref().unwrap().law.params.settle_time - 1e-9, "{} {touchdown}", plan.origin);
        let expected = 1000.0 - (plan.origin + 4.0) * 100.0;
        assert!((balance as f64 - expected).abs() <= 1.0, "{balance} control steps in the balance, origin {}", plan.origin);
        // The stance foot of the task is now where the step put it.
        assert!((after.x - landed.x).abs() < 0.03, "{after:?} {landed:?}");
        // Right after the restart (the new task's pause) the observation's COG target is the new task's
        // standing target, not the episode's first (they differ by the step).
        let config = EnvConfig { residual_scale: 0.0, stepping: true, ..nominal(EnvConfig::one_leg()) };
        let mut env = NaoEnv::new(config).unwrap();
        env.reset(Some(0), Some(vec![ScriptedPush { time: 0.2, body: "torso".into(), impulse: [-2.4, 0.0, 0.0], duration: 0.1 }])).unwrap();
        let zero = vec![0.0f32; env.action_dim()];
        while env.task.as_ref().unwrap().restarts == 0 {
            assert!(!env.step(&zero).unwrap().terminated);
        }
        let names = env.observation_names();
        let (cx, tx) = ["com_x", "com_target_x"].map(|n| names.iter().position(|m| m == n).unwrap()).into();
        let obs = env.observation();
        let (com, target) = (center_of_mass(&env.nominal, &mut Data::new(&env.nominal), env.sim.q()), env.task.as_ref().unwrap().task.initial_com());
        // Both relative to the soles' midpoint: their difference is the target's offset from the COG.
        let want = target.x - com.x;
        assert!((target.x - env.com0.x).abs() > 0.01, "{target:?} {:?}", env.com0);
        assert!(((obs[tx] - obs[cx]) as f64 - want).abs() < 1e-5, "{} vs {want}", obs[tx] - obs[cx]);
    }

    #[test]
    fn balance_stepping_observes_the_cog_target_a_step_moved_to_and_v2_the_first() {
        // NaoBalance on the nominal robot, zero residual, 2.45 N·s backward at 1 s: the stepping law steps a
        // sole back and settles the COG over the new support. Observed (relative to the soles' midpoint):
        // its COG target is the law's standing target, which the step moved; as NaoBalance-v2
        // (observe_step_target and step_recentre off) the episode's first. Both runs are the same bit for bit
        // until the touchdown.
        let run = |v3: bool| {
            let config = EnvConfig { residual_scale: 0.0, stepping: true, observe_step_target: v3, step_recentre: v3, ..nominal(EnvConfig::balance()) };
            let mut env = NaoEnv::new(config).unwrap();
            env.reset(Some(0), Some(vec![ScriptedPush { time: 1.0, body: "torso".into(), impulse: [-2.45, 0.0, 0.0], duration: 0.1 }])).unwrap();
            let zero = vec![0.0f32; env.action_dim()];
            let mut trace = Vec::new();
            for _ in 0..300 {
                let out = env.step(&zero).unwrap();
                assert!(!out.terminated, "{:?} at {}", out.failure, env.sim.time());
                let stepped = env.stepping.as_ref().unwrap().law.steps.iter().any(|s| s.touchdown_time.is_some());
                trace.push((stepped, env.observation().to_vec()));
            }
            (env, trace)
        };
        let ((new, a), (old, b)) = (run(true), run(false));
        let first_touchdown = a.iter().position(|(stepped, _)| *stepped).expect("a step");
        assert_eq!(first_touchdown, b.iter().position(|(stepped, _)| *stepped).unwrap());
        assert!(a[..first_touchdown] == b[..first_touchdown]);
        let names = new.observation_names();
        let index = |n: &str| names.iter().position(|m| m == n).unwrap();
        let law = &new.stepping.as_ref().unwrap().law;
        assert!((law.stand_com - new.com0).xy().norm() > 0.01, "the step moved the target: {:?} {:?}", law.stand_com, new.com0);
        // The observed target minus the observed COG is the target's offset from the COG (nominal robot,
        // no sensor noise: the measured joints are the simulated ones).
        for (env, want) in [(&new, law.stand_com), (&old, old.com0)] {
            let com = center_of_mass(&env.nominal, &mut Data::new(&env.nominal), env.sim.q());
            let obs = env.observation();
            for (k, axis) in ["x", "y"].iter().enumerate() {
                let seen = (obs[index(&format!("com_target_{axis}"))] - obs[index(&format!("com_{axis}"))]) as f64;
                assert!((seen - (want[k] - com[k])).abs() < 1e-5, "{axis}: {seen} vs {}", want[k] - com[k]);
            }
        }
    }

    #[test]
    fn one_leg_stepping_changes_nothing_without_a_push_nor_on_one_foot() {
        // With no push the stepping law never steps nor softens the PD: every observation and reward is
        // the no-step env's, bit for bit, through the pause, shift, lift and into the balance, on
        // default-randomised robots.
        for seed in 0..3u64 {
            let run = |stepping: bool| {
                let mut env = NaoEnv::new(EnvConfig { stepping, ..EnvConfig::one_leg() }).unwrap();
                env.reset(Some(seed), Some(vec![])).unwrap();
                let a = vec![0.05f32; env.action_dim()];
                let mut trace: Vec<u64> = Vec::new();
                for _ in 0..450 {
                    let out = env.step(&a).unwrap();
                    trace.extend(env.observation().iter().map(|x| x.to_bits() as u64));
                    trace.push(out.reward.to_bits());
                    trace.extend(env.sim().q().iter().chain(env.sim().v()).map(|x| x.to_bits()));
                    if out.terminated {
                        break;
                    }
                }
                (trace, env.task.as_ref().unwrap().restarts)
            };
            let (off, on) = (run(false), run(true));
            assert_eq!(on.1, 0);
            assert!(off.0 == on.0, "seed {seed}: the runs differ");
        }
        // A push on one foot (the balance, from 4 s) that ends the task is not met by a step: the episode
        // ends as the no-step law's, at the same state (observation, time, q and v).
        let (failure, _, on) = one_leg_pushed(true, 2.5, 0.0, 5.0);
        let (failure_off, _, off) = one_leg_pushed(false, 2.5, 0.0, 5.0);
        assert!(failure.is_some() && failure == failure_off);
        assert!(on.task.as_ref().unwrap().stepping.as_ref().unwrap().law.steps.is_empty());
        assert!(on.observation() == off.observation() && on.sim.time() == off.sim.time());
        let bits = |e: &NaoEnv| e.sim.q().iter().chain(e.sim.v()).map(|x| x.to_bits()).collect::<Vec<_>>();
        assert!(bits(&on) == bits(&off));
    }
}
