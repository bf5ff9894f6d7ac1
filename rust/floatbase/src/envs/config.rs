//! Settings of the NAO environments, each validated with an error that names it.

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
    /// No analytic law: the action is the whole torque (pure RL).
    None,
}

/// Where the policy's action enters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ResidualMode {
    /// Added to the joint torques (N·m, `residual_scale` × effort limit at |a| = 1).
    Torque,
    /// Added to the COG reference (`residual_scale` × 2 cm) and the IK posture targets (`residual_scale` ×
    /// 0.2 rad) at |a| = 1.
    Cog,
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
}

impl EnvConfig {
    /// `NaoBalance-v0`: both feet, random torso pushes.
    pub fn balance() -> EnvConfig {
        EnvConfig {
            task: TaskKind::Balance,
            base: BaseLaw::Qr,
            residual: ResidualMode::Torque,
            residual_scale: 0.1,
            control_hz: 100.0,
            sim_dt: 0.001,
            max_episode_steps: 1000,
            pushes: PushConfig { impulse: (0.5, 2.5), interval: (2.0, 4.0), duration: 0.1, bodies: vec!["torso".into()] },
            randomization: Randomization { mass: 0.1, com_offset: 0.005, friction: (0.6, 1.0), motor_strength: (0.9, 1.1), latency: 2 },
            noise: SensorNoise { gyro: 0.01, accelerometer: 0.05, encoder: 0.001, encoder_velocity: 0.02, fsr: 0.2 },
        }
    }

    /// `NaoOneLeg-v0`: the balance task's sequence on the left foot, smaller pushes.
    pub fn one_leg() -> EnvConfig {
        EnvConfig {
            task: TaskKind::OneLeg,
            max_episode_steps: 1200,
            pushes: PushConfig { impulse: (0.3, 1.5), interval: (2.0, 4.0), duration: 0.1, bodies: vec!["torso".into()] },
            ..EnvConfig::balance()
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
        let range = |name: &str, (a, b): (f64, f64), min: f64| {
            if a.is_finite() && b.is_finite() && a >= min && b >= a {
                Ok(())
            } else {
                Err(format!("{name} must be a range (low, high) with {min} <= low <= high, got ({a}, {b})"))
            }
        };
        range("push impulse", self.pushes.impulse, 0.0)?;
        range("push interval", self.pushes.interval, 1e-3)?;
        positive("push duration", self.pushes.duration)?;
        range("friction", self.randomization.friction, 0.0)?;
        range("motor_strength", self.randomization.motor_strength, 0.0)?;
        let r = &self.randomization;
        if !(r.mass >= 0.0 && r.mass < 1.0) {
            return Err(format!("mass randomization must be in [0, 1), got {}", r.mass));
        }
        if !(r.com_offset >= 0.0 && r.com_offset.is_finite()) {
            return Err(format!("com_offset randomization must be >= 0, got {}", r.com_offset));
        }
        let n = &self.noise;
        for (name, x) in [("gyro", n.gyro), ("accelerometer", n.accelerometer), ("encoder", n.encoder), ("encoder_velocity", n.encoder_velocity), ("fsr", n.fsr)] {
            if !(x >= 0.0 && x.is_finite()) {
                return Err(format!("{name} noise must be a finite number >= 0, got {x}"));
            }
        }
        Ok(())
    }
}
