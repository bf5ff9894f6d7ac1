//! The closed loop around the simulated NAO, written once: at every tick a [`Plan`] gives the targets and
//! the contact flags, the balance controller turns them (with the tick's [`Residual`]: a COG offset, a
//! posture offset) into torques, a torque residual is added, the [`Drives`] scale them (motor strength),
//! clamp them and delay them (latency), and the simulator takes one step. The environment, the balance
//! run and the push trials all tick a [`ClosedLoop`].
//!
//! # Position drives
//!
//! A simulator with [`Drive::Position`] takes joint targets, as the NAO's DCM does, and the loop then
//! runs its law once per [`ClosedLoop::control_period`] ticks (the DCM's cycle; the targets are held in
//! between). The whole-body law's torques `τ` become targets through the drive model — torque control
//! through position offsets, as on position-controlled humanoids. The drive's torque in the next step
//! is `kp (q* − q − dt q̇ / 2) − kd q̇` (see `ActuatorOptions::position_drive`), so the target
//!
//! ```text
//! q* = q + τ / kp + (kd / kp + dt / 2) q̇
//! ```
//!
//! makes the drive deliver exactly `τ` at the state the law saw. Over the rest of the cycle the drive is a
//! spring and a damper about that state, `τ − kp Δq − kd Δq̇` (`Δ`: the change since the law ran): the
//! law's torque plus the motor board's fast joint feedback, which the law did not ask for but which
//! only resists motion away from the state it planned from. The alternative — the COG IK's configuration
//! as the target plus a feed-forward offset `τ_ff / kp` — replaces the whole-body law's feedback by the
//! joint PD's stiffness (21.1 N·m/rad), which no longer places the COG over the support: it was not
//! chosen. The loop's model of the drive is the nominal `kp`, `kd` the simulator had when the loop was
//! built (a randomized simulator may have others: the motor boards differ from their model).

use super::balance_task::{BalanceTask, Phase};
use crate::algorithms::forward_kinematics;
use crate::control::{BalanceController, BalanceGains, BalanceTargets, ContactSet, ControlError, ControlInputs, InverseDynamicsLaw};
use crate::model::{Data, ModelError};
use crate::sim::{Drive, Sim, SimError};
use crate::spatial::Vec3;
use std::collections::VecDeque;
use std::fmt;

/// Where a loop's targets come from.
pub trait Plan {
    /// The targets at time `t` (s since the loop's start) into `out` (every field written), given the
    /// simulator at the start of the tick and the controller (whose desired configuration a plan may read,
    /// and which a plan may re-anchor); returns the phase of the balance task (other plans: the pause) and
    /// the flags of the soles to hold (left, right).
    fn plan(&mut self, t: f64, sim: &Sim, ctrl: &mut BalanceController, out: &mut BalanceTargets) -> (Phase, [bool; 2]);

    /// The phase at `t` without planning (an open loop, where no controller runs); the pause by default.
    fn phase_at(&self, _t: f64) -> Phase {
        Phase::Pause
    }
}

/// Standing on both soles, the COG held at `com`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stand {
    pub com: Vec3,
}

impl Plan for Stand {
    fn plan(&mut self, _t: f64, _sim: &Sim, _ctrl: &mut BalanceController, out: &mut BalanceTargets) -> (Phase, [bool; 2]) {
        out.com = self.com;
        out.com_vel = Vec3::zeros();
        out.joints.clear();
        out.frames.clear();
        (Phase::Pause, [true, true])
    }
}

impl Plan for BalanceTask {
    fn plan(&mut self, t: f64, _sim: &Sim, ctrl: &mut BalanceController, out: &mut BalanceTargets) -> (Phase, [bool; 2]) {
        self.targets_into(&ctrl.model, t, &ctrl.ik.q_des, out)
    }

    fn phase_at(&self, t: f64) -> Phase {
        BalanceTask::phase_at(self, t).0
    }
}

/// Which law closes the loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LoopLaw {
    /// The balance controller with the QR law.
    Qr,
    /// The balance controller with the force-measurement law, fed the sole wrenches the simulator's
    /// contacts exert (what a force–torque sensor in each foot would read).
    ForceMeasurement,
    /// No controller: the torques are the residual alone (the plan only gives the phase).
    Open,
    /// No whole-body law: the position drives hold the plan's configuration, as the COG IK follows the
    /// plan kinematically (from the pose the loop (re)started in, with no measured state: the standing
    /// pose, or the balance task's shift, lift and one-foot posture without the COG feedback), plus the
    /// target residual. Position drives only.
    Pose,
}

/// What stands between the commands and the simulator's drives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drives {
    /// Factor on every torque (motors stronger or weaker than the controller's model of them); torque
    /// drives only (a position-drive simulator's gains carry its motors' strength).
    pub strength: f64,
    /// Clamp each torque to its joint's effort limit; with position drives, each target to its joint's
    /// range.
    pub clamp: bool,
    /// Ticks between a command and the step that applies it (zero torques until the first arrives).
    pub latency: usize,
}

impl Default for Drives {
    /// Ideal drives: every command as it is, at once.
    fn default() -> Self {
        Drives { strength: 1.0, clamp: false, latency: 0 }
    }
}

/// What a policy adds at one tick (each part optional).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Residual<'a> {
    /// Added to the plan's COG target (m).
    pub com: Option<Vec3>,
    /// Added to the posture the controller holds (`nq`).
    pub posture: Option<&'a [f64]>,
    /// Added to the controller's torques (`nu`, N·m, in `Sim::actuated_dofs` order).
    pub torque: Option<&'a [f64]>,
    /// Added to the position targets (`nu`, rad, in `Sim::actuated_dofs` order); position drives only.
    pub target: Option<&'a [f64]>,
}

/// Why a tick did not go through.
#[derive(Clone, Debug, PartialEq)]
pub enum TickError {
    /// The controller rejected its inputs.
    Control(ControlError),
    /// The torque or target residual has the wrong length.
    Residual { expected: usize, got: usize },
    /// The loop's law or residual does not fit the simulator's drives.
    Drive(&'static str),
    /// The simulator step failed (it keeps its last finite state).
    Sim(SimError),
}

impl fmt::Display for TickError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TickError::Control(e) => write!(f, "{e}"),
            TickError::Residual { expected, got } => write!(f, "the residual must have {expected} entries, got {got}"),
            TickError::Drive(why) => write!(f, "{why}"),
            TickError::Sim(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for TickError {}

impl From<ControlError> for TickError {
    fn from(e: ControlError) -> Self {
        TickError::Control(e)
    }
}

impl From<SimError> for TickError {
    fn from(e: SimError) -> Self {
        TickError::Sim(e)
    }
}

/// With the force-measurement law, the loop's weight of the simulator's measured sole wrenches against
/// the QR law's planned ones (`BalanceController::measured_weight`, set on the loop's controller and kept
/// across restarts). With the measured wrenches alone (1) the loop through the contacts is unstable on
/// randomised robots: with the envs' default randomisation, zero action and no push, 109 of 200
/// `NaoBalance` robots fall and 195 of 200 in `NaoOneLeg`; with 0.5 none (`examples/force_base_probe.rs`;
/// 0.7–0.9: 2 of 40 on one leg).
pub const MEASURED_WRENCH_WEIGHT: f64 = 0.5;

/// The balance controller on the NAO's soles, the drives and the loop's clock, ticking a simulator.
///
/// The simulator is passed to every tick (the loop does not own it); the controller keeps the model it
/// was built on (the nominal robot, whatever the simulated one becomes).
#[derive(Clone, Debug)]
pub struct ClosedLoop {
    pub ctrl: BalanceController,
    pub law: LoopLaw,
    pub drives: Drives,
    /// Ticks per run of the law (the command is held in between): 1 with torque drives; with position
    /// drives the ticks of 10 ms, the NAO V5 DCM's cycle (the V6's LoLA: 12 ms).
    pub control_period: usize,
    /// With the pose base: add the plan's feed-forward (its inverse dynamics at its own state, through the
    /// drive model) to the targets, so the capped drives hold the plan rather than sag under the load.
    pub pose_feedforward: bool,
    /// The simulator's drive, and its nominal PD gains `(kp, kd)`: the loop's model of the drive.
    drive: Drive,
    drive_gains: (f64, f64),
    dt: f64,
    ticks: usize,
    phase: Phase,
    active: [bool; 2],
    targets: BalanceTargets,
    effort_limits: Vec<f64>,
    /// The actuated coordinates' positions at a tick (`nu`), and each one's range.
    positions: Vec<f64>,
    ranges: Vec<(f64, f64)>,
    /// The sole frames and collision shapes (left, right), for the measured wrenches.
    soles: [usize; 2],
    sole_geoms: [Option<usize>; 2],
    data: Data,
    measured: Vec<f64>,
    /// The last tick's command (after the residual and the drives' strength and clamp).
    command: Vec<f64>,
    delay: VecDeque<Vec<f64>>,
    spare: Vec<Vec<f64>>,
    /// What the drives get until the first command arrives through the latency: no torque, or (position
    /// drives) the targets they hold.
    idle: Vec<f64>,
}

impl ClosedLoop {
    /// A loop whose controller models `sim`'s robot as it is now, starting at its configuration, with the
    /// QR law and ideal drives.
    pub fn new(sim: &Sim, gains: BalanceGains) -> Result<ClosedLoop, ModelError> {
        let model = sim.model().clone();
        let soles = [model.frame_id("l_sole")?, model.frame_id("r_sole")?];
        let sole_geoms = ["l_sole", "r_sole"].map(|n| model.geometries.iter().position(|g| g.name == n));
        let effort_limits = sim.actuated_dofs().iter().map(|&k| model.effort_limit[k]).collect();
        let mut ctrl = BalanceController::new(model.clone(), ContactSet::nao_feet(&model)?, sim.q(), gains);
        ctrl.measured_weight = MEASURED_WRENCH_WEIGHT;
        let nu = sim.nu();
        let actuators = &sim.options().actuators;
        let dt = sim.options().dt;
        let control_period = match actuators.drive {
            Drive::Torque => 1,
            Drive::Position => ((0.01 / dt).round() as usize).max(1),
        };
        let ranges = sim.actuated_dofs().iter().map(|&k| {
            let j = &model.joints[model.dof_joint[k]];
            let iq = j.idx_q + (k - j.idx_v);
            (model.lower_limit[iq], model.upper_limit[iq])
        });
        let mut positions = vec![0.0; nu];
        sim.actuator_positions_into(sim.q(), &mut positions);
        Ok(ClosedLoop {
            ctrl,
            law: LoopLaw::Qr,
            pose_feedforward: false,
            drives: Drives::default(),
            control_period,
            drive: actuators.drive,
            drive_gains: (actuators.kp, actuators.kd),
            dt,
            ticks: 0,
            phase: Phase::Pause,
            active: [true, true],
            targets: BalanceTargets::default(),
            effort_limits,
            positions,
            ranges: ranges.collect(),
            soles,
            sole_geoms,
            data: Data::new(&model),
            measured: Vec::with_capacity(12),
            command: vec![0.0; nu],
            delay: VecDeque::new(),
            spare: Vec::new(),
            idle: vec![0.0; nu],
        })
    }

    /// Back to the start at `sim`'s configuration (the clock at zero, both soles held, no command in
    /// flight), the controller restarted with `gains`; the law and the drives are kept.
    pub fn restart(&mut self, sim: &Sim, gains: BalanceGains) {
        self.ctrl.restart(sim.q(), gains);
        self.dt = sim.options().dt;
        self.ticks = 0;
        self.phase = Phase::Pause;
        self.active = [true, true];
        self.command.fill(0.0);
        self.spare.extend(self.delay.drain(..));
    }

    /// The simulator's drive the loop commands.
    pub fn drive(&self) -> Drive {
        self.drive
    }

    /// Time since the start (s): ticks × the simulator's step.
    pub fn time(&self) -> f64 {
        self.ticks as f64 * self.dt
    }

    pub fn ticks(&self) -> usize {
        self.ticks
    }

    /// The phase the plan gave at the last tick.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The soles held at the last tick (left, right).
    pub fn active(&self) -> [bool; 2] {
        self.active
    }

    /// The targets the controller was given at the last tick (with the COG residual).
    pub fn targets(&self) -> &BalanceTargets {
        &self.targets
    }

    /// The last tick's command (`nu`), before the latency: the controller's torques plus the residual,
    /// scaled and clamped by the drives; with position drives the targets (rad).
    pub fn last_command(&self) -> &[f64] {
        &self.command
    }

    /// The effort limits of the actuated joints (`Sim::actuated_dofs` order).
    pub fn effort_limits(&self) -> &[f64] {
        &self.effort_limits
    }

    /// One tick: [`ClosedLoop::command`], then [`ClosedLoop::advance`].
    pub fn tick<P: Plan + ?Sized>(&mut self, sim: &mut Sim, plan: &mut P, residual: &Residual) -> Result<(), TickError> {
        self.command(sim, plan, residual)?;
        // A command that is not finite (the law driven out of its range, e.g. by a huge residual) is the
        // closed loop diverging, as a simulator state that is not finite would be: nothing is applied.
        if self.command.iter().any(|x| !x.is_finite()) {
            return Err(TickError::Sim(SimError::Diverged { time: sim.time() }));
        }
        self.advance(sim)?;
        Ok(())
    }

    /// The first half of a tick, at the simulator's current state: the plan, the controller, the residual
    /// and the drives' strength and clamp; returns the command (nothing is applied yet). Between the runs
    /// of the law (see [`ClosedLoop::control_period`]) the last command is held and `residual` is not
    /// read.
    pub fn command<P: Plan + ?Sized>(&mut self, sim: &Sim, plan: &mut P, residual: &Residual) -> Result<&[f64], TickError> {
        let nu = self.command.len();
        for r in [residual.torque, residual.target].into_iter().flatten() {
            if r.len() != nu {
                return Err(TickError::Residual { expected: nu, got: r.len() });
            }
        }
        let position = self.drive == Drive::Position;
        if !position && (self.law == LoopLaw::Pose || residual.target.is_some()) {
            return Err(TickError::Drive("a pose base and a target residual need position drives (drive='position')"));
        }
        if !self.ticks.is_multiple_of(self.control_period) {
            return Ok(&self.command);
        }
        let t = self.time();
        let dt = self.dt * self.control_period as f64;
        if self.law == LoopLaw::Open {
            self.phase = plan.phase_at(t);
            self.command.fill(0.0);
        } else if self.law == LoopLaw::Pose {
            let (phase, active) = plan.plan(t, sim, &mut self.ctrl, &mut self.targets);
            self.phase = phase;
            self.active = active;
            let inputs = ControlInputs { targets: &self.targets, active: &self.active, law: InverseDynamicsLaw::Qr, posture_offset: None, dt };
            if self.pose_feedforward {
                // The plan's inverse dynamics through the drive model at the plan's own state:
                // q* = q_des + τ_ff / kp + (kd / kp + dt / 2) q̇_des (no measured state).
                self.ctrl.feedforward(&inputs)?;
                let tau = self.ctrl.last.tau.as_slice();
                sim.actuator_positions_into(self.ctrl.ik.q_des.as_slice(), &mut self.command);
                let (kp, kd) = self.drive_gains;
                let lead = kd / kp + 0.5 * self.dt;
                for ((x, t), &k) in self.command.iter_mut().zip(tau).zip(sim.actuated_dofs()) {
                    *x += t / kp + lead * self.ctrl.ik.v_des[k];
                }
            } else {
                let q_des = self.ctrl.kinematic_plan(&inputs)?;
                sim.actuator_positions_into(q_des, &mut self.command);
            }
        } else {
            let (phase, active) = plan.plan(t, sim, &mut self.ctrl, &mut self.targets);
            self.phase = phase;
            self.active = active;
            if let Some(c) = residual.com {
                for k in 0..3 {
                    self.targets.com[k] += c[k];
                }
            }
            let law = if self.law == LoopLaw::ForceMeasurement {
                self.measure_wrenches(sim);
                InverseDynamicsLaw::ForceMeasurement { measured: &self.measured }
            } else {
                InverseDynamicsLaw::Qr
            };
            let inputs = ControlInputs { targets: &self.targets, active: &self.active, law, posture_offset: residual.posture, dt };
            let solution = self.ctrl.compute(sim.q(), sim.v(), &inputs)?;
            self.command.copy_from_slice(solution.tau.as_slice());
        }
        if let Some(r) = residual.torque {
            for (x, r) in self.command.iter_mut().zip(r) {
                *x += r;
            }
        }
        if position {
            self.targets_from_torques(sim);
            if let Some(r) = residual.target {
                for (x, r) in self.command.iter_mut().zip(r) {
                    *x += r;
                }
            }
            if self.drives.clamp {
                for (x, (lo, hi)) in self.command.iter_mut().zip(&self.ranges) {
                    *x = x.max(*lo).min(*hi);
                }
            }
            return Ok(&self.command);
        }
        let Drives { strength, clamp, .. } = self.drives;
        for (x, l) in self.command.iter_mut().zip(&self.effort_limits) {
            *x *= strength;
            if clamp {
                *x = x.clamp(-l, *l);
            }
        }
        Ok(&self.command)
    }

    /// With position drives, the torques in `command` into the targets that make the drives deliver them
    /// at the simulator's state, `q* = q + τ / kp + (kd / kp + dt / 2) q̇` (see the module's doc); the
    /// pose base's command is its targets already.
    fn targets_from_torques(&mut self, sim: &Sim) {
        if self.law == LoopLaw::Pose {
            return;
        }
        let (kp, kd) = self.drive_gains;
        sim.actuator_positions_into(sim.q(), &mut self.positions);
        let lead = kd / kp + 0.5 * self.dt;
        for ((x, q), &k) in self.command.iter_mut().zip(&self.positions).zip(sim.actuated_dofs()) {
            *x = q + *x / kp + lead * sim.v()[k];
        }
    }

    /// The second half of a tick: the command through the latency, one simulator step. The clock
    /// advances whether or not the step goes through.
    pub fn advance(&mut self, sim: &mut Sim) -> Result<(), SimError> {
        let mut tau = self.spare.pop().unwrap_or_default();
        tau.clear();
        tau.extend_from_slice(&self.command);
        self.delay.push_back(tau);
        let applied = if self.delay.len() > self.drives.latency { self.delay.pop_front() } else { None };
        let result = match applied.as_deref() {
            Some(u) => sim.step(u),
            None => {
                if self.drive == Drive::Position {
                    self.idle.copy_from_slice(sim.targets());
                }
                sim.step(&self.idle)
            }
        };
        if let Some(v) = applied {
            self.spare.push(v);
        }
        self.ticks += 1;
        result
    }

    /// The sole wrenches `[f; n]` (moments about each sole frame) the simulator's contacts exert, for the
    /// held soles, into `measured` (kinematics of the controller's model at the simulator's `q`).
    fn measure_wrenches(&mut self, sim: &Sim) {
        let model = &self.ctrl.model;
        forward_kinematics(model, &mut self.data, sim.q());
        let n = 6 * self.active.iter().filter(|a| **a).count();
        let w = &mut self.measured;
        w.clear();
        w.resize(n, 0.0);
        let mut r = 0;
        for k in 0..2 {
            if !self.active[k] {
                continue;
            }
            let f = &model.frames[self.soles[k]];
            let origin = self.data.o_m_i[f.parent_joint].compose(&f.placement).trans;
            for c in sim.contacts().iter().filter(|c| Some(c.contact.geometry) == self.sole_geoms[k]) {
                let n = (c.contact.point - origin).cross(&c.force);
                for a in 0..3 {
                    w[6 * r + a] += c.force[a];
                    w[6 * r + 3 + a] += n[a];
                }
            }
            r += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::ControlInputs;
    use crate::model::nao::nao;
    use crate::sim::SimOptions;
    use crate::tasks::BalanceTaskParams;

    fn standing() -> Sim {
        let mut sim = Sim::new(nao(), SimOptions::default()).unwrap();
        sim.reset_standing().unwrap();
        sim
    }

    fn same(a: &Sim, b: &Sim) -> bool {
        a.q().iter().chain(a.v()).zip(b.q().iter().chain(b.v())).all(|(x, y)| x.to_bits() == y.to_bits())
    }

    /// The loop is the task, the controller and the simulator ticked by hand, bit for bit (through the
    /// lift, a contact switch).
    #[test]
    fn the_loop_is_the_task_the_controller_and_the_simulator_by_hand() {
        let (mut a, mut b) = (standing(), standing());
        let params = BalanceTaskParams { sides: vec![crate::tasks::Side::Left], ..Default::default() };
        let model = a.model().clone();
        let mut task_a = BalanceTask::new(&model, a.q(), params.clone()).unwrap();
        let mut task_b = BalanceTask::new(&model, b.q(), params).unwrap();
        let mut lp = ClosedLoop::new(&a, BalanceGains::default()).unwrap();
        let mut ctrl = BalanceController::new(model.clone(), ContactSet::nao_feet(&model).unwrap(), b.q(), BalanceGains::default());
        let lift = (task_a.params.start_pause + task_a.params.shift_time + 0.5) / a.options().dt;
        let mut switched = false;
        for tick in 0..lift as usize {
            lp.tick(&mut a, &mut task_a, &Residual::default()).unwrap();
            let t = tick as f64 * b.options().dt;
            let (phase, targets, flags) = task_b.targets(&model, t, &ctrl.ik.q_des);
            let tau = ctrl.compute(b.q(), b.v(), &ControlInputs::new(&targets, &flags, b.options().dt)).unwrap().tau.clone();
            b.step(tau.as_slice()).unwrap();
            assert!(same(&a, &b), "tick {tick}");
            assert_eq!((lp.phase(), lp.active()), (phase, flags));
            switched |= flags != [true, true];
        }
        assert!(switched, "the run never reached the lift");
    }

    /// An open loop applies the torque residual alone, scaled by the motor strength, clamped to the
    /// effort limits, and `latency` ticks late (zero torques until then).
    #[test]
    fn the_drives_scale_clamp_and_delay_the_command() {
        let mut sim = standing();
        let mut lp = ClosedLoop::new(&sim, BalanceGains::default()).unwrap();
        lp.law = LoopLaw::Open;
        lp.drives = Drives { strength: 0.5, clamp: true, latency: 2 };
        let limits = lp.effort_limits().to_vec();
        let residual: Vec<f64> = limits.iter().enumerate().map(|(i, l)| if i % 2 == 0 { 3.0 * l } else { 0.1 * l }).collect();
        let want: Vec<f64> = residual.iter().zip(&limits).map(|(r, l)| (0.5 * r).clamp(-l, *l)).collect();
        let mut by_hand = standing();
        let zeros = vec![0.0; limits.len()];
        let mut stand = Stand { com: Vec3::zeros() };
        for tick in 0..4 {
            lp.tick(&mut sim, &mut stand, &Residual { torque: Some(&residual), ..Residual::default() }).unwrap();
            assert_eq!(lp.last_command(), &want[..]);
            by_hand.step(if tick < 2 { &zeros } else { &want }).unwrap();
            assert!(same(&sim, &by_hand), "tick {tick}");
        }
        assert_eq!(lp.ticks(), 4);
        assert_eq!(lp.time(), 4.0 * sim.options().dt);
        let short = vec![0.0; 3];
        let e = lp.tick(&mut sim, &mut stand, &Residual { torque: Some(&short), ..Residual::default() }).unwrap_err();
        assert_eq!(e, TickError::Residual { expected: limits.len(), got: 3 });
        // A restart drops the commands in flight and the clock.
        lp.restart(&sim, BalanceGains::default());
        assert_eq!((lp.ticks(), lp.active()), (0, [true, true]));
    }

    fn standing_position() -> Sim {
        let mut options = SimOptions::default();
        options.actuators.drive = Drive::Position;
        let mut sim = Sim::new(nao(), options).unwrap();
        sim.reset_standing().unwrap();
        sim
    }

    /// With position drives the targets `q + τ / kp + (kd / kp + dt / 2) q̇` make the drives deliver the
    /// law's torques in the next step, and the law runs once per control period (the targets held).
    #[test]
    fn position_targets_deliver_the_law_torques_and_are_held_for_a_period() {
        let mut sim = standing_position();
        let mut lp = ClosedLoop::new(&sim, BalanceGains::default()).unwrap();
        assert_eq!(lp.control_period, 10);
        let com = crate::algorithms::center_of_mass(sim.model(), &mut Data::new(sim.model()), sim.q());
        let mut stand = Stand { com };
        let mut checked = 0;
        let (kp, kd, dt) = (sim.options().actuators.kp, sim.options().actuators.kd, sim.options().dt);
        for tick in 0..200 {
            lp.command(&sim, &mut stand, &Residual::default()).unwrap();
            let targets = lp.last_command().to_vec();
            let (q, v) = (sim.q().to_vec(), sim.v().to_vec());
            lp.advance(&mut sim).unwrap();
            assert_eq!(sim.targets(), &targets[..]);
            if tick % 10 == 0 {
                // The drive's torque at the state the law saw, kp (q* − q − dt q̇ / 2) − kd q̇, is the law's
                // (the drives are far from their caps standing); the step then takes its damping at the
                // end-of-step speed.
                let tau = lp.ctrl.last.tau.as_slice();
                let mut at = vec![0.0; sim.nu()];
                sim.actuator_positions_into(&q, &mut at);
                for (i, &k) in sim.actuated_dofs().iter().enumerate() {
                    let drive = kp * (targets[i] - at[i] - 0.5 * dt * v[k]) - kd * v[k];
                    assert!(tau[i].abs() < 0.9 * lp.effort_limits()[i]);
                    assert!((drive - tau[i]).abs() <= 1e-9 * (1.0 + tau[i].abs()), "tick {tick}, actuator {i}: drive {drive}, law {}", tau[i]);
                    let implicit = drive - (kd + 0.5 * dt * kp) * (sim.v()[k] - v[k]);
                    assert!((sim.drive_torques()[i] - implicit).abs() < 1e-12, "tick {tick}, actuator {i}");
                }
                checked += 1;
            } else {
                assert!(held_equal(&targets, &lp), "tick {tick}: the targets changed between runs of the law");
            }
        }
        assert_eq!(checked, 20);
        let z = crate::algorithms::center_of_mass(sim.model(), &mut Data::new(sim.model()), sim.q()).z;
        assert!((z - com.z).abs() < 2e-3, "the COG sagged {} m", com.z - z);
    }

    fn held_equal(targets: &[f64], lp: &ClosedLoop) -> bool {
        targets.iter().zip(lp.last_command()).all(|(a, b)| a.to_bits() == b.to_bits())
    }

    /// The pose base holds the configuration of the (re)start while the plan asks for nothing else (the
    /// IK at its target), plus the target residual; until the first command arrives through the latency
    /// the drives hold their targets; a torque simulator refuses the pose base.
    #[test]
    fn the_pose_base_holds_the_start_pose_and_latency_holds_the_targets() {
        let mut sim = standing_position();
        let start = sim.targets().to_vec();
        let mut lp = ClosedLoop::new(&sim, BalanceGains::default()).unwrap();
        lp.law = LoopLaw::Pose;
        lp.drives = Drives { strength: 1.0, clamp: true, latency: 3 };
        lp.control_period = 1;
        let offset: Vec<f64> = (0..sim.nu()).map(|i| if i % 3 == 0 { 0.01 } else { 0.0 }).collect();
        let com = crate::algorithms::center_of_mass(sim.model(), &mut Data::new(sim.model()), sim.q());
        let mut stand = Stand { com };
        let mut sent: Vec<Vec<f64>> = Vec::new();
        for tick in 0..5 {
            lp.tick(&mut sim, &mut stand, &Residual { target: Some(&offset), ..Residual::default() }).unwrap();
            sent.push(lp.last_command().to_vec());
            let want: Vec<f64> = start.iter().zip(&offset).map(|(s, o)| s + o).collect();
            let err = lp.last_command().iter().zip(&want).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(err < 1e-9, "tick {tick}: the pose moved by {err}");
            if tick < 3 {
                assert_eq!(sim.targets(), &start[..], "tick {tick}");
            } else {
                assert_eq!(sim.targets(), &sent[tick - 3][..], "tick {tick}");
            }
        }
        let torque = standing();
        let mut lp = ClosedLoop::new(&torque, BalanceGains::default()).unwrap();
        lp.law = LoopLaw::Pose;
        assert!(matches!(lp.command(&torque, &mut stand, &Residual::default()), Err(TickError::Drive(_))));
    }

    /// On the one-leg task the pose base follows the task kinematically: by the one-foot balance the
    /// targets have shifted the COG over the stance sole and lifted the other, as the law's plan does,
    /// with no measured state in them (the same targets whatever the simulated robot does).
    #[test]
    fn the_pose_base_follows_the_task_without_feedback() {
        let (mut a, mut b) = (standing_position(), standing_position());
        let model = a.model().clone();
        let params = BalanceTaskParams { sides: vec![crate::tasks::Side::Left], ..Default::default() };
        let mut task_a = BalanceTask::new(&model, a.q(), params.clone()).unwrap();
        let mut task_b = BalanceTask::new(&model, b.q(), params).unwrap();
        let (mut la, mut lb) = (ClosedLoop::new(&a, BalanceGains::default()).unwrap(), ClosedLoop::new(&b, BalanceGains::default()).unwrap());
        la.law = LoopLaw::Pose;
        lb.law = LoopLaw::Pose;
        // b is pushed hard: its targets must not change.
        let lift = task_a.params.start_pause + task_a.params.shift_time + task_a.params.lift_time + 0.2;
        let ticks = (lift / a.options().dt) as usize;
        for tick in 0..ticks {
            if tick == 300 {
                b.push(1, Vec3::new(5.0, 0.0, 0.0), 0.1).unwrap();
            }
            la.tick(&mut a, &mut task_a, &Residual::default()).unwrap();
            lb.tick(&mut b, &mut task_b, &Residual::default()).unwrap();
            assert_eq!(la.last_command(), lb.last_command(), "tick {tick}");
        }
        // ... while the push did move b: it is far from where a is.
        let moved = a.q().iter().zip(b.q()).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        assert!(moved > 0.05, "the push moved b by only {moved}");
        assert!(matches!(la.phase(), Phase::Balance(_)), "{:?}", la.phase());
        assert_eq!(la.active(), [true, false]);
        // The plan's configuration: COG over the left sole, right sole lifted.
        let mut data = Data::new(&model);
        let com = crate::algorithms::center_of_mass(&model, &mut data, &la.ctrl.ik.q_des);
        let sole = |name: &str, data: &Data| {
            let f = &model.frames[model.frame_id(name).unwrap()];
            data.o_m_i[f.parent_joint].compose(&f.placement).trans
        };
        let (l, r) = (sole("l_sole", &data), sole("r_sole", &data));
        assert!((com.y - l.y).abs() < 0.02 && (com.y - r.y).abs() > 0.04, "COG y {} over left {} / right {}", com.y, l.y, r.y);
        assert!(r.z - l.z > 0.01, "right sole {} above left {}", r.z, l.z);
    }
}
