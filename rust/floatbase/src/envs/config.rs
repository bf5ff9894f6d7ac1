//! Settings of the NAO environments, each validated with an error that names it, and their keyword spec
//! ([`EnvKwargs`]: the Python environments' keyword arguments, with the defaults and bounds of
//! [`EnvConfig::from_kwargs`]).

use crate::model::Model;
use crate::sim::Drive;
use crate::spec::{self, de_helpers as de, SpecError};
use serde::{Deserialize, Serialize};

/// What the robot is asked to do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TaskKind {
    /// Stand on both feet while pushes hit the torso.
    Balance,
    /// The balance task's sequence: COG shift, lift, one-foot balance.
    OneLeg,
}

/// The analytic law under the policy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BaseLaw {
    /// Balance controller with the QR law (no contact forces needed).
    Qr,
    /// Balance controller with the force-measurement law fed the measured sole wrenches.
    Force,
    /// No analytic law: the action is the whole torque (pure RL; torque drives).
    None,
    /// No analytic law: the position drives hold the standing pose — in the one-leg task the task's
    /// configuration, the COG IK following its shift, lift and one-foot posture kinematically (no COG
    /// feedback) — and the action moves their targets (pure RL as legged-robot RL is usually done;
    /// position drives).
    Pose,
}

/// Where the policy's action enters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ResidualMode {
    /// Added to the joint torques (N·m, `residual_scale` × effort limit at |a| = 1).
    Torque,
    /// Added to the COG reference (`residual_scale` × 2 cm) and the IK posture targets (`residual_scale` ×
    /// 0.2 rad) at |a| = 1.
    Cog,
    /// Added to the position drives' targets (rad, `residual_scale` × [`TARGET_RANGE`] at |a| = 1);
    /// position drives.
    Target,
}

/// The joint-target offset (rad) of a target action at |a| = 1 and `residual_scale` 1: ±0.5 rad about the
/// base's targets, the scale of the position actions of legged-robot RL (0.25–0.5 rad). With the
/// default residual scale of 0.1 a residual moves a target by up to 0.05 rad, about 1.05 N·m of drive
/// torque at kp = 21.1 N·m/rad (a third of a leg motor's limit).
pub const TARGET_RANGE: f64 = 0.5;

impl TaskKind {
    pub const NAMES: [&'static str; 2] = ["balance", "one_leg"];
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }
}

impl BaseLaw {
    pub const NAMES: [&'static str; 4] = ["qr", "force", "none", "pose"];
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }
}

impl ResidualMode {
    pub const NAMES: [&'static str; 3] = ["torque", "cog", "target"];
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }
}

/// Random pushes during an episode.
#[derive(Clone, Debug, PartialEq)]
pub struct PushConfig {
    /// Impulse magnitude range (N·s), horizontal, uniform direction.
    pub impulse: (f64, f64),
    /// Time between pushes (s), uniform.
    pub interval: (f64, f64),
    pub duration: f64,
    /// Bodies (link or frame names) a push may hit.
    pub bodies: Vec<String>,
    /// The task phases (names of [`PHASE_NAMES`]) in which random pushes apply: a push falling due in
    /// another phase is drawn as usual (the random stream stays the same) and dropped. By default all.
    pub phases: Vec<String>,
    /// The probability that an episode has random pushes at all, drawn at each reset (only when below 1,
    /// so that at the default 1 the random stream is that of every earlier version); the other episodes
    /// have none, the condition the comparison counts losses to model error in. In [0, 1].
    pub probability: f64,
}

/// The task's phases by their code (`Phase::code`), as the observation's phase one-hot names them; the
/// balance task's `"pause"` is also its `done`, and `NaoBalance` stands in `"pause"` throughout.
pub const PHASE_NAMES: [&str; 7] = ["pause", "shift", "lift", "balance", "put_down", "settle", "shift_back"];

fn all_phases() -> Vec<String> {
    PHASE_NAMES.iter().map(|p| p.to_string()).collect()
}

/// A push an evaluation asks for at a given time.
#[derive(Clone, Debug, PartialEq)]
pub struct ScriptedPush {
    pub time: f64,
    pub body: String,
    pub impulse: [f64; 3],
    pub duration: f64,
}

/// Domain randomization of the simulated robot (the controller keeps the nominal model).
#[derive(Clone, Debug, PartialEq)]
pub struct Randomization {
    /// Each link's mass scaled by a factor in [1 − m, 1 + m].
    pub mass: f64,
    /// Each link's COM moved by up to this (m) per axis.
    pub com_offset: f64,
    /// Friction coefficient range.
    pub friction: (f64, f64),
    /// Delivered torque scaled by a factor in this range.
    pub motor_strength: (f64, f64),
    /// Torque command delay in simulator steps, uniform in [0, latency].
    pub latency: usize,
}

/// Standard deviations of the sensor noise.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorNoise {
    pub gyro: f64,
    pub accelerometer: f64,
    pub encoder: f64,
    pub encoder_velocity: f64,
    pub fsr: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct EnvConfig {
    pub task: TaskKind,
    pub base: BaseLaw,
    pub residual: ResidualMode,
    pub residual_scale: f64,
    pub control_hz: f64,
    pub sim_dt: f64,
    pub max_episode_steps: usize,
    pub pushes: PushConfig,
    pub randomization: Randomization,
    pub noise: SensorNoise,
    /// The robot: one hip yaw-pitch motor for both legs, as the NAO has (25 actuators, `-v2`), or the two
    /// joints independent (26 actuators, `-v1`).
    pub shared_hip_yaw_pitch: bool,
    /// What the actions reach the robot as: joint torques at every simulator step (the law at 1 kHz), or
    /// position targets and the law at the control rate, as the NAO's DCM takes them.
    pub drive: Drive,
    /// The analytic base takes capture-point steps when a push drives the capture point out of the feet
    /// (`control::stepping`; `base="qr"` or `"force"`): standing in `NaoBalance`, and in `NaoOneLeg`'s
    /// double-support phases, after which the task starts over (`tasks::task_plan`).
    pub stepping: bool,
    /// The pose base adds the plan's feed-forward to its targets: the QR law's inverse dynamics of the
    /// planned motion at the plan's own state (no measured state), through the drive model, so the capped
    /// drives hold the plan rather than sag under the robot's weight (`base="pose"` only).
    pub pose_feedforward: bool,
    /// The one-leg task's lift must lift: from this fraction of the lift phase on, the lifted sole bearing
    /// load ends the episode as failed, as it does in the one-foot balance after it (`-v3`: 0.5, when the
    /// plan has the sole half-way up; 1: only from the balance on, as `-v2`, where a policy could keep a
    /// sole corner on the ground through the lift as a third support). In [0, 1]; the balance task has no
    /// lift and takes only the default.
    pub lift_clear_after: f64,
    /// The one-leg task's lift: the lifted leg's knee flexes by this (rad) over the lift, its hip and ankle
    /// pitch by half as much the other way, so the sole rises level (`BalanceTaskParams::lift`). `-v4`: 1.5
    /// (the sole ≈ 6 cm up); `-v3` and before: 0.7 (≈ 1.5 cm, low enough that pushes brought it down). In
    /// [0, 1.5]; the balance task has no lift and takes only the default.
    pub lift_knee: f64,
    /// The one-leg task's lifted leg rolls away from the stance leg by this (rad) over the lift, its ankle
    /// back by as much (`BalanceTaskParams::lift_roll`), keeping the high-lifted foot clear of the stance
    /// leg. `-v4`: 0.2; `-v3` and before: 0. In [0, 0.3]; the balance task takes only the default.
    pub lift_roll: f64,
    /// The one-leg task's stance-side arm, raised sideways by this (rad of shoulder roll) along the COG
    /// shift and held up on one foot (`BalanceTaskParams::arm_abduction`): its mass out over the stance
    /// foot eases the stance hip roll, which the lifted leg's roll loads. `-v4`: 1.0 (the stance hip roll
    /// peaks at 0.79 of its limit on the nominal robot, 0.81 at 0.9); `-v3` and before: 0.9. In [0, 1];
    /// the balance task takes only the default.
    pub arm_abduction: f64,
    /// The task phases (names of [`PHASE_NAMES`]) in which the action acts: in the others it is taken as
    /// zero (the base alone, and no residual penalty), as if the policy had sent zeros. By default all.
    pub residual_phases: Vec<String>,
    /// With `stepping` in the balance task, the observed COG target is the stepping law's standing target,
    /// which a step moves to the new support's centre (`NaoBalance-v3`); false: the episode's first
    /// throughout, stale after a step (`NaoBalance-v2`). The one-leg task always observes its plan's
    /// target (its restarts after a step included) and takes only the default, true.
    pub observe_step_target: bool,
    /// With `stepping`, at rest after a step the law re-anchors its IK where the soles now lie, brings the
    /// COG to the settle goal at the standing height and restarts with a fresh budget of steps
    /// (`SteppingParams::recentre`; the `-v3` envs); false: the IK stays anchored at the touchdown, the
    /// robot standing off the goal (`NaoBalance-v2`, whose episode has one budget of steps, and
    /// `NaoOneLeg-v2`).
    pub step_recentre: bool,
}

/// [`EnvConfig::lift_clear_after`] of `NaoOneLeg-v3`: the lifted sole clear of the ground from half-way
/// through the lift (the plan's min-jerk lift has the sole frame 7 mm up by then on the nominal robot; the
/// law's lifted sole, over the comparison's randomised one-foot robots, has its lowest box corner 4.4 mm
/// up, median, and 12.9 mm at the lift's end: `training/lift_clearance.py --law`).
pub const LIFT_CLEAR_AFTER: f64 = 0.5;

/// [`EnvConfig::lift_knee`] of `NaoOneLeg-v4`: the lifted knee flexes 1.5 rad (to ≈ 2.0 rad of its 2.11
/// limit), the sole ≈ 6 cm up. At `-v3`'s 0.7 (the sole ≈ 1.5 cm up) most pushes the law lost on one foot
/// brought the lifted sole down (144 of its 193 lost pushed episodes of the comparison's protocol); at 1.5
/// its 50 % impulse there is 2.25 N·s instead of 1.62 (CHANGELOG.md).
pub const LIFT_KNEE: f64 = 1.5;
/// [`EnvConfig::lift_roll`] of `NaoOneLeg-v4`: without it the high-lifted foot comes in over the stance
/// foot (its sole 7 mm from the stance leg's centre line), with it the two stay ≥ 1.6 cm apart.
pub const LIFT_ROLL: f64 = 0.2;
/// [`EnvConfig::arm_abduction`] of `NaoOneLeg-v4`.
pub const ARM_ABDUCTION: f64 = 1.0;
/// The largest [`EnvConfig::lift_knee`] (rad): the knee's range ends 0.1 rad beyond it from the standing 0.5.
pub const MAX_LIFT_KNEE: f64 = 1.5;

impl EnvConfig {
    /// `NaoBalance-v1`: both feet, random torso pushes.
    pub fn balance() -> EnvConfig {
        EnvConfig {
            task: TaskKind::Balance,
            base: BaseLaw::Qr,
            residual: ResidualMode::Torque,
            residual_scale: 0.1,
            control_hz: 100.0,
            sim_dt: 0.001,
            max_episode_steps: 1000,
            pushes: PushConfig { impulse: (0.5, 2.5), interval: (2.0, 4.0), duration: 0.1, bodies: vec!["torso".into()], phases: all_phases(), probability: 1.0 },
            randomization: Randomization { mass: 0.1, com_offset: 0.005, friction: (0.6, 1.0), motor_strength: (0.9, 1.1), latency: 2 },
            noise: SensorNoise { gyro: 0.01, accelerometer: 0.05, encoder: 0.001, encoder_velocity: 0.02, fsr: 0.2 },
            shared_hip_yaw_pitch: true,
            drive: Drive::Torque,
            stepping: false,
            pose_feedforward: false,
            lift_clear_after: LIFT_CLEAR_AFTER,
            lift_knee: LIFT_KNEE,
            lift_roll: LIFT_ROLL,
            arm_abduction: ARM_ABDUCTION,
            residual_phases: all_phases(),
            observe_step_target: true,
            step_recentre: true,
        }
    }

    /// `NaoOneLeg-v1`: the balance task's sequence on the left foot, smaller pushes.
    pub fn one_leg() -> EnvConfig {
        EnvConfig {
            task: TaskKind::OneLeg,
            max_episode_steps: 1200,
            pushes: PushConfig { impulse: (0.3, 1.5), interval: (2.0, 4.0), duration: 0.1, bodies: vec!["torso".into()], phases: all_phases(), probability: 1.0 },
            ..EnvConfig::balance()
        }
    }

    /// The one-leg task's plan on the left foot (the balance run without end) with this configuration's
    /// lift and stance arm.
    pub fn one_leg_task_params(&self) -> crate::tasks::BalanceTaskParams {
        let k = self.lift_knee;
        crate::tasks::BalanceTaskParams {
            sides: vec![crate::tasks::Side::Left],
            balance_time: 1e6,
            lift: [-0.5 * k, k, -0.5 * k],
            lift_roll: self.lift_roll,
            arm_abduction: self.arm_abduction,
            ..crate::tasks::BalanceTaskParams::default()
        }
    }

    /// Simulator steps per control step.
    pub fn substeps(&self) -> usize {
        (1.0 / (self.control_hz * self.sim_dt)).round() as usize
    }

    pub fn validate(&self) -> Result<(), String> {
        let positive = |name: &str, x: f64| if x > 0.0 && x.is_finite() { Ok(()) } else { Err(format!("{name} must be a positive number, got {x}")) };
        positive("sim_dt", self.sim_dt)?;
        positive("control_hz", self.control_hz)?;
        let ratio = 1.0 / (self.control_hz * self.sim_dt);
        if ratio < 1.0 - 1e-9 || (ratio - ratio.round()).abs() > 1e-6 {
            return Err(format!("control_hz ({}) must divide the simulation rate 1/sim_dt ({})", self.control_hz, 1.0 / self.sim_dt));
        }
        if !(self.residual_scale >= 0.0 && self.residual_scale.is_finite()) {
            return Err(format!("residual_scale must be a finite number >= 0, got {}", self.residual_scale));
        }
        if self.max_episode_steps == 0 {
            return Err("max_episode_steps must be at least 1".into());
        }
        match (self.drive, self.base, self.residual) {
            (Drive::Torque, BaseLaw::Pose, _) => return Err("base='pose' holds the pose through position drives: it needs drive='position'".into()),
            (Drive::Torque, _, ResidualMode::Target) => return Err("residual='target' moves position targets: it needs drive='position'".into()),
            (Drive::Position, BaseLaw::None, _) => {
                return Err("base='none' commands torques: with drive='position' the pure-RL base is base='pose'".into());
            }
            (Drive::Position, _, ResidualMode::Torque) => {
                return Err("residual='torque' adds torques: with drive='position' the residual is 'target' (rad) or 'cog'".into());
            }
            (_, BaseLaw::None | BaseLaw::Pose, ResidualMode::Cog) => {
                return Err(format!("residual='cog' needs an analytic base law (base='qr' or 'force'), not base='{}'", self.base.name()));
            }
            _ => {}
        }
        if self.stepping && !matches!(self.base, BaseLaw::Qr | BaseLaw::Force) {
            return Err(format!("stepping=True is the analytic base's (base='qr' or 'force'), not base='{}'", self.base.name()));
        }
        if self.pose_feedforward && self.base != BaseLaw::Pose {
            return Err(format!("pose_feedforward=True is the pose base's feed-forward (base='pose'), not base='{}'", self.base.name()));
        }
        if !(0.0..=1.0).contains(&self.lift_clear_after) {
            return Err(format!("lift_clear_after must be a fraction of the lift in [0, 1], got {}", self.lift_clear_after));
        }
        if self.task == TaskKind::Balance && self.lift_clear_after != LIFT_CLEAR_AFTER {
            return Err(format!("lift_clear_after={} is the one-leg task's (task='one_leg'): the balance task has no lift", self.lift_clear_after));
        }
        if !(0.0..=MAX_LIFT_KNEE).contains(&self.lift_knee) {
            return Err(format!("lift_knee must be in [0, {MAX_LIFT_KNEE}] rad, got {}", self.lift_knee));
        }
        if !(0.0..=crate::tasks::MAX_LIFT_ROLL).contains(&self.lift_roll) {
            return Err(format!("lift_roll must be in [0, {}] rad, got {}", crate::tasks::MAX_LIFT_ROLL, self.lift_roll));
        }
        if !(0.0..=crate::tasks::MAX_ARM_ABDUCTION).contains(&self.arm_abduction) {
            return Err(format!("arm_abduction must be in [0, {}] rad, got {}", crate::tasks::MAX_ARM_ABDUCTION, self.arm_abduction));
        }
        if self.task == TaskKind::Balance {
            for (name, x, default, why) in [
                ("lift_knee", self.lift_knee, LIFT_KNEE, "no lift"),
                ("lift_roll", self.lift_roll, LIFT_ROLL, "no lift"),
                ("arm_abduction", self.arm_abduction, ARM_ABDUCTION, "no one-foot phase"),
            ] {
                if x != default {
                    return Err(format!("{name}={x} is the one-leg task's (task='one_leg'): the balance task has {why}"));
                }
            }
        }
        if self.task == TaskKind::OneLeg && !self.observe_step_target {
            return Err("observe_step_target=False is the balance task's (task='balance', as NaoBalance-v2): the one-leg task always observes its plan's target".into());
        }
        let range = |name: &str, (a, b): (f64, f64), min: f64| {
            if a.is_finite() && b.is_finite() && a >= min && b >= a {
                Ok(())
            } else {
                Err(format!("{name} must be a range (low, high) with {min} <= low <= high, got ({a}, {b})"))
            }
        };
        range("push_impulse", self.pushes.impulse, 0.0)?;
        range("push_interval", self.pushes.interval, 1e-3)?;
        positive("push_duration", self.pushes.duration)?;
        if !(0.0..=1.0).contains(&self.pushes.probability) {
            return Err(format!("push_probability must be in [0, 1], got {}", self.pushes.probability));
        }
        for (name, phases) in [("push_phases", &self.pushes.phases), ("residual_phases", &self.residual_phases)] {
            if let Some(p) = phases.iter().find(|p| !PHASE_NAMES.contains(&p.as_str())) {
                return Err(format!("{name}: unknown phase '{p}' (one of {PHASE_NAMES:?})"));
            }
            if phases.is_empty() {
                return Err(format!("{name} must name at least one phase"));
            }
        }
        range("friction", self.randomization.friction, 0.0)?;
        range("motor_strength", self.randomization.motor_strength, 0.0)?;
        let r = &self.randomization;
        if !(r.mass >= 0.0 && r.mass < 1.0) {
            return Err(format!("mass_randomization must be in [0, 1), got {}", r.mass));
        }
        if !(r.com_offset >= 0.0 && r.com_offset.is_finite()) {
            return Err(format!("com_randomization must be >= 0, got {}", r.com_offset));
        }
        let n = &self.noise;
        for (name, x) in [("gyro_noise", n.gyro), ("accelerometer_noise", n.accelerometer), ("encoder_noise", n.encoder), ("encoder_velocity_noise", n.encoder_velocity), ("fsr_noise", n.fsr)] {
            if !(x >= 0.0 && x.is_finite()) {
                return Err(format!("{name} must be a finite number >= 0, got {x}"));
            }
        }
        Ok(())
    }
}

/// The keyword arguments of the NAO environments (besides `render_mode`, `render_width` and
/// `render_height`, which only Python's renderer reads), each `None` for its default. Ranges are `(low,
/// high)` or one number `x` for `(x, x)`; `push_bodies` one name or several.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvKwargs {
    /// `"balance"` (the default) or `"one_leg"`: which of [`EnvConfig::balance`] and [`EnvConfig::one_leg`]
    /// the other defaults are from.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::text")]
    pub task: Option<String>,
    /// `"qr"`, `"force"`, `"none"` (torque drives) or `"pose"` (position drives).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::text")]
    pub base: Option<String>,
    /// `"torque"` (torque drives; their default), `"target"` (position drives; their default) or `"cog"`.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::text")]
    pub residual: Option<String>,
    /// At least 0; by default 1 with `base="none"` or `"pose"` (the action is then the whole torque, as a
    /// fraction of the effort limits, or the targets' whole offset from the pose), else the task's (0.1).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub residual_scale: Option<f64>,
    /// N·s, within [0, 1000].
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::range")]
    pub push_impulse: Option<(f64, f64)>,
    /// s, within [0.001, 1e6].
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::range")]
    pub push_interval: Option<(f64, f64)>,
    /// s, in (0, 10].
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub push_duration: Option<f64>,
    /// At least one link or frame name.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::names", serialize_with = "spec::names_tuple")]
    pub push_bodies: Option<Vec<String>>,
    /// At least one of the phases of [`PHASE_NAMES`]; by default all.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::names", serialize_with = "spec::names_tuple")]
    pub push_phases: Option<Vec<String>>,
    /// In [0, 1).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub mass_randomization: Option<f64>,
    /// m, in [0, 0.1].
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub com_randomization: Option<f64>,
    /// Within [0, 10].
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::range")]
    pub friction: Option<(f64, f64)>,
    /// Within [0, 10].
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::range")]
    pub motor_strength: Option<(f64, f64)>,
    /// Simulator steps, in [0, 1000].
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::int")]
    pub latency: Option<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub gyro_noise: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub accelerometer_noise: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub encoder_noise: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub encoder_velocity_noise: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub fsr_noise: Option<f64>,
    /// Hz, > 0, dividing 1 / `sim_dt`: 100 by default, the NAO V5 DCM's rate (the V6's LoLA runs at
    /// 1000 / 12 ≈ 83.3 Hz: `control_hz=1000/12`).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub control_hz: Option<f64>,
    /// s, in (0, 0.01].
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub sim_dt: Option<f64>,
    /// In [1, 1e9].
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::int")]
    pub max_episode_steps: Option<i64>,
    /// True (the default, the robot: 25 actuators) or False (26 independent joints, as `-v1`).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::boolean")]
    pub shared_hip_yaw_pitch: Option<bool>,
    /// `"torque"` (the default) or `"position"`.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::text")]
    pub drive: Option<String>,
    /// False (the default) or True: the analytic base's capture-point steps (in the one-leg task, in its
    /// double-support phases).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::boolean")]
    pub stepping: Option<bool>,
    /// False (the default) or True: the pose base's targets carry the plan's feed-forward (`base="pose"`).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::boolean")]
    pub pose_feedforward: Option<bool>,
    /// In [0, 1]: the fraction of the one-leg task's lift from which the lifted sole must be off the ground
    /// (0.5 by default; 1 as `NaoOneLeg-v2`); the balance task, which has no lift, takes only the default.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub lift_clear_after: Option<f64>,
    /// In [0, 1.5] rad: the one-leg task's knee flexion over the lift, hip and ankle pitch half as much
    /// back, the sole level (1.5 by default, `NaoOneLeg-v4`; 0.7 as `-v3`); the balance task takes only the
    /// default.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub lift_knee: Option<f64>,
    /// In [0, 0.3] rad: the one-leg task's lifted leg rolled away from the stance leg over the lift, the
    /// ankle back (0.2 by default, `NaoOneLeg-v4`; 0 as `-v3`); the balance task takes only the default.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub lift_roll: Option<f64>,
    /// In [0, 1] rad: the one-leg task's stance-side arm raised sideways on one foot (1.0 by default,
    /// `NaoOneLeg-v4`; 0.9 as `-v3`); the balance task takes only the default.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub arm_abduction: Option<f64>,
    /// At least one of the phases of [`PHASE_NAMES`]: the phases the action acts in (by default all; in the
    /// others it is taken as zero).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::names", serialize_with = "spec::names_tuple")]
    pub residual_phases: Option<Vec<String>>,
    /// In [0, 1]: the probability that an episode has random pushes (1 by default; the others have none).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub push_probability: Option<f64>,
    /// True (the default) or False (as `NaoBalance-v2`): with `stepping=True` in the balance task, whether
    /// the observed COG target follows the stepping law's standing target after a step; the one-leg task
    /// takes only the default.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::boolean")]
    pub observe_step_target: Option<bool>,
    /// True (the default) or False (as `NaoBalance-v2`, `NaoOneLeg-v2`): with `stepping=True`, whether the
    /// law re-anchors and recentres at rest after a step, with a fresh budget of steps.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::boolean")]
    pub step_recentre: Option<bool>,
}

impl EnvKwargs {
    /// The keyword names, in order.
    pub fn names() -> &'static [&'static str] {
        spec::field_names::<EnvKwargs>()
    }
}

/// The keywords of the random pushes' distribution that an environment takes while it runs
/// ([`NaoEnv::set_random_pushes`](super::NaoEnv::set_random_pushes), what a push curriculum sets between
/// rollouts), as the constructor's keywords of the same names; each `None` leaves its value.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomPushKwargs {
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::range")]
    pub push_impulse: Option<(f64, f64)>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::range")]
    pub push_interval: Option<(f64, f64)>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub push_probability: Option<f64>,
}

impl EnvConfig {
    /// The configuration of keyword arguments: the defaults of `task` for those not given, every value
    /// checked (an error naming the keyword), then [`EnvConfig::validate`].
    pub fn from_kwargs(k: &EnvKwargs) -> Result<EnvConfig, SpecError> {
        let mut c = match k.task.as_deref() {
            None => EnvConfig::balance(),
            Some(t) => [EnvConfig::balance, EnvConfig::one_leg][spec::choice("task", t, &TaskKind::NAMES)?](),
        };
        if let Some(d) = &k.drive {
            c.drive = [Drive::Torque, Drive::Position][spec::choice("drive", d, &Drive::NAMES)?];
        }
        if let Some(b) = &k.base {
            c.base = [BaseLaw::Qr, BaseLaw::Force, BaseLaw::None, BaseLaw::Pose][spec::choice("base", b, &BaseLaw::NAMES)?];
        }
        c.residual = match &k.residual {
            Some(r) => [ResidualMode::Torque, ResidualMode::Cog, ResidualMode::Target][spec::choice("residual", r, &ResidualMode::NAMES)?],
            None if c.drive == Drive::Position => ResidualMode::Target,
            None => c.residual,
        };
        c.residual_scale = match k.residual_scale {
            Some(x) => spec::at_least("residual_scale", x, 0.0)?,
            None if matches!(c.base, BaseLaw::None | BaseLaw::Pose) => 1.0,
            None => c.residual_scale,
        };
        if let Some(r) = k.push_impulse {
            c.pushes.impulse = spec::range("push_impulse", r, 0.0, 1e3)?;
        }
        if let Some(r) = k.push_interval {
            c.pushes.interval = spec::range("push_interval", r, 1e-3, 1e6)?;
        }
        if let Some(d) = k.push_duration {
            c.pushes.duration = spec::at_most("push_duration", spec::positive("push_duration", d)?, 10.0, " s")?;
        }
        if let Some(b) = &k.push_bodies {
            if b.is_empty() {
                return Err(SpecError::new("push_bodies", "push_bodies must name at least one body"));
            }
            c.pushes.bodies = b.clone();
        }
        if let Some(ps) = &k.push_phases {
            c.pushes.phases = phase_list("push_phases", ps)?;
        }
        if let Some(m) = k.mass_randomization {
            if spec::at_least("mass_randomization", m, 0.0)? >= 1.0 {
                return Err(SpecError::new(
                    "mass_randomization",
                    format!("mass_randomization must be in [0, 1) (each link's mass is scaled by a factor in [1 - m, 1 + m]), got {}", spec::num(m)),
                ));
            }
            c.randomization.mass = m;
        }
        if let Some(x) = k.com_randomization {
            c.randomization.com_offset = spec::at_most("com_randomization", spec::at_least("com_randomization", x, 0.0)?, 0.1, " m")?;
        }
        if let Some(r) = k.friction {
            c.randomization.friction = spec::range("friction", r, 0.0, 10.0)?;
        }
        if let Some(r) = k.motor_strength {
            c.randomization.motor_strength = spec::range("motor_strength", r, 0.0, 10.0)?;
        }
        if let Some(n) = k.latency {
            c.randomization.latency = spec::integer("latency", n, 0, 1000)? as usize;
        }
        let n = &mut c.noise;
        for (name, given, field) in [
            ("gyro_noise", k.gyro_noise, &mut n.gyro),
            ("accelerometer_noise", k.accelerometer_noise, &mut n.accelerometer),
            ("encoder_noise", k.encoder_noise, &mut n.encoder),
            ("encoder_velocity_noise", k.encoder_velocity_noise, &mut n.encoder_velocity),
            ("fsr_noise", k.fsr_noise, &mut n.fsr),
        ] {
            if let Some(x) = given {
                *field = spec::at_least(name, x, 0.0)?;
            }
        }
        if let Some(x) = k.control_hz {
            c.control_hz = spec::positive("control_hz", x)?;
        }
        if let Some(x) = k.sim_dt {
            c.sim_dt = spec::at_most("sim_dt", spec::positive("sim_dt", x)?, 0.01, " s")?;
        }
        if let Some(n) = k.max_episode_steps {
            c.max_episode_steps = spec::integer("max_episode_steps", n, 1, 1_000_000_000)? as usize;
        }
        if let Some(b) = k.shared_hip_yaw_pitch {
            c.shared_hip_yaw_pitch = b;
        }
        if let Some(b) = k.stepping {
            c.stepping = b;
        }
        if let Some(b) = k.pose_feedforward {
            c.pose_feedforward = b;
        }
        if let Some(x) = k.lift_clear_after {
            c.lift_clear_after = spec::at_most("lift_clear_after", spec::at_least("lift_clear_after", x, 0.0)?, 1.0, "")?;
        }
        if let Some(x) = k.lift_knee {
            c.lift_knee = spec::at_most("lift_knee", spec::at_least("lift_knee", x, 0.0)?, MAX_LIFT_KNEE, " rad")?;
        }
        if let Some(x) = k.lift_roll {
            c.lift_roll = spec::at_most("lift_roll", spec::at_least("lift_roll", x, 0.0)?, crate::tasks::MAX_LIFT_ROLL, " rad")?;
        }
        if let Some(x) = k.arm_abduction {
            c.arm_abduction = spec::at_most("arm_abduction", spec::at_least("arm_abduction", x, 0.0)?, crate::tasks::MAX_ARM_ABDUCTION, " rad")?;
        }
        if let Some(ps) = &k.residual_phases {
            c.residual_phases = phase_list("residual_phases", ps)?;
        }
        if let Some(x) = k.push_probability {
            c.pushes.probability = spec::at_most("push_probability", spec::at_least("push_probability", x, 0.0)?, 1.0, "")?;
        }
        if let Some(b) = k.observe_step_target {
            c.observe_step_target = b;
        }
        if let Some(b) = k.step_recentre {
            c.step_recentre = b;
        }
        c.validate().map_err(|message| {
            let first = message.split([' ', '=', ':']).next().unwrap_or("");
            SpecError { keyword: first.to_string(), message }
        })?;
        Ok(c)
    }

    /// This configuration with the random pushes' keywords of `k` in place of its own, checked as the
    /// constructor checks them (an error naming the keyword).
    pub fn with_random_pushes(&self, k: &RandomPushKwargs) -> Result<EnvConfig, SpecError> {
        let mut kw = self.to_kwargs();
        kw.push_impulse = k.push_impulse.or(kw.push_impulse);
        kw.push_interval = k.push_interval.or(kw.push_interval);
        kw.push_probability = k.push_probability.or(kw.push_probability);
        EnvConfig::from_kwargs(&kw)
    }

    /// Every keyword argument, which [`EnvConfig::from_kwargs`] reads back as this configuration.
    pub fn to_kwargs(&self) -> EnvKwargs {
        let (p, r, n) = (&self.pushes, &self.randomization, &self.noise);
        EnvKwargs {
            task: Some(self.task.name().into()),
            base: Some(self.base.name().into()),
            residual: Some(self.residual.name().into()),
            residual_scale: Some(self.residual_scale),
            push_impulse: Some(p.impulse),
            push_interval: Some(p.interval),
            push_duration: Some(p.duration),
            push_bodies: Some(p.bodies.clone()),
            push_phases: Some(p.phases.clone()),
            mass_randomization: Some(r.mass),
            com_randomization: Some(r.com_offset),
            friction: Some(r.friction),
            motor_strength: Some(r.motor_strength),
            latency: Some(r.latency as i64),
            gyro_noise: Some(n.gyro),
            accelerometer_noise: Some(n.accelerometer),
            encoder_noise: Some(n.encoder),
            encoder_velocity_noise: Some(n.encoder_velocity),
            fsr_noise: Some(n.fsr),
            control_hz: Some(self.control_hz),
            sim_dt: Some(self.sim_dt),
            max_episode_steps: Some(self.max_episode_steps as i64),
            shared_hip_yaw_pitch: Some(self.shared_hip_yaw_pitch),
            drive: Some(self.drive.name().into()),
            stepping: Some(self.stepping),
            pose_feedforward: Some(self.pose_feedforward),
            lift_clear_after: Some(self.lift_clear_after),
            lift_knee: Some(self.lift_knee),
            lift_roll: Some(self.lift_roll),
            arm_abduction: Some(self.arm_abduction),
            residual_phases: Some(self.residual_phases.clone()),
            push_probability: Some(p.probability),
            observe_step_target: Some(self.observe_step_target),
            step_recentre: Some(self.step_recentre),
        }
    }
}

/// A keyword's list of phase names, each one of [`PHASE_NAMES`], in their order and each once: the
/// configuration, not the spelling, is what is kept (an empty list is `validate`'s error).
fn phase_list(keyword: &str, names: &[String]) -> Result<Vec<String>, SpecError> {
    for p in names {
        spec::choice(keyword, p, &PHASE_NAMES)?;
    }
    Ok(PHASE_NAMES.iter().filter(|n| names.iter().any(|p| p == *n)).map(|n| n.to_string()).collect())
}

/// One scripted push of `reset(pushes=[...])`, each entry `None` when not given: `time` (s, >= 0),
/// `body` (a link or frame of the model), `impulse` (N·s, world, at most 1000 per axis), `duration` (s,
/// in (0, 10]; by default the configured push duration).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PushKwargs {
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub time: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::text")]
    pub body: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::vector")]
    pub impulse: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub duration: Option<f64>,
}

impl PushKwargs {
    pub fn names() -> &'static [&'static str] {
        spec::field_names::<PushKwargs>()
    }
}

/// Why a body cannot take a push: no link or frame of that name, or one fixed to the world (joint 0).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum PushBodyError {
    Unknown,
    FixedToWorld,
}

impl PushBodyError {
    /// The one text of this error for `body`, wherever a push body is checked (the env's `push_bodies`,
    /// a scripted push, a push set mid-episode); callers prefix the argument's name.
    pub(crate) fn message(self, body: &str) -> String {
        match self {
            PushBodyError::Unknown => format!("unknown push body '{body}' (a link or frame of the NAO, e.g. 'torso', 'Head', 'LTibia')"),
            PushBodyError::FixedToWorld => format!("push body '{body}' is fixed to the world and cannot be pushed"),
        }
    }
}

/// The joint whose body a push on `body` (a link or frame of `model`) acts on.
pub(crate) fn push_joint(model: &Model, body: &str) -> Result<usize, PushBodyError> {
    let f = model.frame_id(body).map_err(|_| PushBodyError::Unknown)?;
    match model.frames[f].parent_joint {
        0 => Err(PushBodyError::FixedToWorld),
        joint => Ok(joint),
    }
}

impl ScriptedPush {
    /// The push of `k`, named `name` in errors (`"pushes[0]"`, its entries `"pushes[0]['time']"`), on a
    /// body of `model`; `duration` when `k` gives none.
    pub fn from_kwargs(k: &PushKwargs, name: &str, model: &Model, duration: f64) -> Result<ScriptedPush, SpecError> {
        let entry = |key: &str| format!("{name}['{key}']");
        let missing = |key: &str| SpecError::new(name, format!("{name} is missing '{key}'"));
        let time = spec::at_least(&entry("time"), k.time.ok_or_else(|| missing("time"))?, 0.0)?;
        let body = k.body.clone().ok_or_else(|| missing("body"))?;
        push_joint(model, &body).map_err(|e| SpecError::new(name, format!("{name}: {}", e.message(&body))))?;
        let impulse = k.impulse.ok_or_else(|| missing("impulse"))?;
        spec::finite_all(&entry("impulse"), &impulse)?;
        if impulse.iter().any(|x| x.abs() > 1e3) {
            return Err(SpecError::new(name, format!("{} must be at most 1000 N·s per axis", entry("impulse"))));
        }
        let duration = match k.duration {
            Some(d) => spec::at_most(&entry("duration"), spec::positive(&entry("duration"), d)?, 10.0, " s")?,
            None => duration,
        };
        Ok(ScriptedPush { time, body, impulse, duration })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base_none_defaults_residual_scale_to_one() {
        let k = EnvKwargs { base: Some("none".into()), ..EnvKwargs::default() };
        assert_eq!(EnvConfig::from_kwargs(&k).unwrap().residual_scale, 1.0);
        let k = EnvKwargs { base: Some("none".into()), residual_scale: Some(0.5), ..EnvKwargs::default() };
        assert_eq!(EnvConfig::from_kwargs(&k).unwrap().residual_scale, 0.5);
        assert_eq!(EnvConfig::from_kwargs(&EnvKwargs::default()).unwrap().residual_scale, 0.1);
    }

    /// Position drives default to the target residual; the pose base to the whole action range.
    #[test]
    fn position_drives_take_target_residuals_and_the_pose_base() {
        let k = EnvKwargs { drive: Some("position".into()), ..EnvKwargs::default() };
        let c = EnvConfig::from_kwargs(&k).unwrap();
        assert_eq!((c.drive, c.base, c.residual, c.residual_scale, c.control_hz), (Drive::Position, BaseLaw::Qr, ResidualMode::Target, 0.1, 100.0));
        let k = EnvKwargs { drive: Some("position".into()), base: Some("pose".into()), ..EnvKwargs::default() };
        let c = EnvConfig::from_kwargs(&k).unwrap();
        assert_eq!((c.base, c.residual, c.residual_scale), (BaseLaw::Pose, ResidualMode::Target, 1.0));
        assert_eq!(EnvConfig::from_kwargs(&c.to_kwargs()).unwrap(), c);
        // The V6's LoLA cycle, 12 ms.
        let k = EnvKwargs { drive: Some("position".into()), control_hz: Some(1000.0 / 12.0), ..EnvKwargs::default() };
        assert_eq!(EnvConfig::from_kwargs(&k).unwrap().substeps(), 12);
    }

    #[test]
    fn defaults_are_the_task_presets_and_kwargs_round_trip() {
        assert_eq!(EnvConfig::from_kwargs(&EnvKwargs::default()).unwrap(), EnvConfig::balance());
        let one = EnvConfig::from_kwargs(&EnvKwargs { task: Some("one_leg".into()), ..EnvKwargs::default() }).unwrap();
        assert_eq!(one, EnvConfig::one_leg());
        let mut c = EnvConfig::one_leg();
        c.base = BaseLaw::Force;
        c.pushes.impulse = (1.0, 1.0);
        c.pushes.phases = vec!["shift".into(), "balance".into()];
        c.residual_phases = vec!["balance".into(), "put_down".into()];
        c.pushes.probability = 0.7;
        c.randomization.latency = 0;
        assert_eq!(EnvConfig::from_kwargs(&c.to_kwargs()).unwrap(), c);
    }

    #[test]
    fn bad_values_name_their_keyword() {
        let bad = [
            (EnvKwargs { base: Some("pd".into()), ..Default::default() }, "base must be one of 'qr', 'force', 'none', 'pose', got 'pd'"),
            (EnvKwargs { residual_scale: Some(-0.1), ..Default::default() }, "residual_scale must be >= 0"),
            (EnvKwargs { push_impulse: Some((2.0, 1.0)), ..Default::default() }, "push_impulse must be a range (low, high)"),
            (EnvKwargs { latency: Some(-1), ..Default::default() }, "latency must be an integer in [0, 1000]"),
            (EnvKwargs { sim_dt: Some(0.1), ..Default::default() }, "sim_dt must be at most 0.01 s"),
            (EnvKwargs { control_hz: Some(300.0), ..Default::default() }, "control_hz (300) must divide"),
            (EnvKwargs { push_bodies: Some(vec![]), ..Default::default() }, "push_bodies must name at least one body"),
            (EnvKwargs { push_phases: Some(vec![]), ..Default::default() }, "push_phases must name at least one phase"),
            (EnvKwargs { push_phases: Some(vec!["balance".into(), "swing".into()]), ..Default::default() }, "push_phases must be one of 'pause', 'shift', 'lift'"),
            (EnvKwargs { residual_phases: Some(vec![]), ..Default::default() }, "residual_phases must name at least one phase"),
            (EnvKwargs { push_probability: Some(1.5), ..Default::default() }, "push_probability must be at most 1"),
            (EnvKwargs { push_probability: Some(-0.1), ..Default::default() }, "push_probability must be >= 0, got -0.1"),
            (EnvKwargs { task: Some("one_leg".into()), observe_step_target: Some(false), ..Default::default() }, "observe_step_target=False is the balance task's"),
            (EnvKwargs { residual_phases: Some(vec!["stand".into()]), ..Default::default() }, "residual_phases must be one of 'pause', 'shift', 'lift'"),
            (EnvKwargs { drive: Some("velocity".into()), ..Default::default() }, "drive must be one of 'torque', 'position', got 'velocity'"),
            (EnvKwargs { base: Some("pose".into()), ..Default::default() }, "base='pose' holds the pose through position drives"),
            (EnvKwargs { residual: Some("target".into()), ..Default::default() }, "residual='target' moves position targets"),
            (EnvKwargs { drive: Some("position".into()), base: Some("none".into()), ..Default::default() }, "base='none' commands torques"),
            (EnvKwargs { drive: Some("position".into()), residual: Some("torque".into()), ..Default::default() }, "residual='torque' adds torques"),
            (EnvKwargs { drive: Some("position".into()), base: Some("pose".into()), residual: Some("cog".into()), ..Default::default() }, "residual='cog' needs an analytic base"),
            (EnvKwargs { base: Some("none".into()), stepping: Some(true), ..Default::default() }, "stepping=True is the analytic base's"),
            (EnvKwargs { pose_feedforward: Some(true), ..Default::default() }, "pose_feedforward=True is the pose base's feed-forward (base='pose'), not base='qr'"),
            (EnvKwargs { lift_clear_after: Some(0.3), ..Default::default() }, "lift_clear_after=0.3 is the one-leg task's (task='one_leg'): the balance task has no lift"),
            (EnvKwargs { task: Some("one_leg".into()), lift_clear_after: Some(1.5), ..Default::default() }, "lift_clear_after must be at most 1, got 1.5"),
            (EnvKwargs { lift_knee: Some(0.7), ..Default::default() }, "lift_knee=0.7 is the one-leg task's (task='one_leg'): the balance task has no lift"),
            (EnvKwargs { lift_roll: Some(0.0), ..Default::default() }, "lift_roll=0 is the one-leg task's (task='one_leg'): the balance task has no lift"),
            (EnvKwargs { task: Some("one_leg".into()), lift_knee: Some(1.6), ..Default::default() }, "lift_knee must be at most 1.5 rad, got 1.6"),
            (EnvKwargs { task: Some("one_leg".into()), lift_roll: Some(-0.1), ..Default::default() }, "lift_roll must be >= 0, got -0.1"),
            (EnvKwargs { arm_abduction: Some(0.9), ..Default::default() }, "arm_abduction=0.9 is the one-leg task's (task='one_leg')"),
            (EnvKwargs { task: Some("one_leg".into()), arm_abduction: Some(1.2), ..Default::default() }, "arm_abduction must be at most 1 rad, got 1.2"),
        ];
        for (k, msg) in bad {
            let e = EnvConfig::from_kwargs(&k).unwrap_err();
            assert!(e.message.starts_with(msg), "{} vs {msg}", e.message);
            // The keyword named is a keyword of the env (not empty, not a word of the message) and the one
            // the message begins with.
            assert!(EnvKwargs::names().contains(&e.keyword.as_str()), "'{}' from {}", e.keyword, e.message);
            assert!(msg.starts_with(&e.keyword), "{}", e.keyword);
        }
    }

    #[test]
    fn scripted_pushes_are_checked_with_their_index() {
        let m = Model::nao();
        let k = PushKwargs { time: Some(1.0), body: Some("torso".into()), impulse: Some([1.0, 0.0, 0.0]), duration: None };
        assert_eq!(ScriptedPush::from_kwargs(&k, "pushes[0]", &m, 0.1).unwrap().duration, 0.1);
        let tail = PushKwargs { body: Some("tail".into()), ..k.clone() };
        assert!(ScriptedPush::from_kwargs(&tail, "pushes[2]", &m, 0.1).unwrap_err().message.starts_with("pushes[2]: unknown push body 'tail'"));
        let late = PushKwargs { time: Some(-1.0), ..k.clone() };
        assert_eq!(ScriptedPush::from_kwargs(&late, "pushes[0]", &m, 0.1).unwrap_err().message, "pushes[0]['time'] must be >= 0, got -1");
        let none = PushKwargs { impulse: None, ..k };
        assert_eq!(ScriptedPush::from_kwargs(&none, "pushes[0]", &m, 0.1).unwrap_err().message, "pushes[0] is missing 'impulse'");
    }

    #[test]
    fn the_keyword_names_are_the_fields() {
        let names = EnvKwargs::names();
        assert_eq!(names.len(), 34);
        assert_eq!(names[0], "task");
        assert_eq!(names[7..9], ["push_bodies", "push_phases"]);
        assert_eq!(names[21], "max_episode_steps");
        assert_eq!(names[22], "shared_hip_yaw_pitch");
        assert_eq!(names[23], "drive");
        assert_eq!(names[24], "stepping");
        assert_eq!(names[25], "pose_feedforward");
        assert_eq!(names[26], "lift_clear_after");
        assert_eq!(names[27..30], ["lift_knee", "lift_roll", "arm_abduction"]);
        assert_eq!(names[30], "residual_phases");
        assert_eq!(names[31], "push_probability");
        assert_eq!(names[32], "observe_step_target");
        assert_eq!(names[33], "step_recentre");
    }
}
