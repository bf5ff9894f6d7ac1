//! The joint drives: torque saturation with a DC-motor torque–speed line, viscous damping, regularized
//! Coulomb friction and reflected rotor inertia (armature), driven either by torque commands or, as the
//! NAO's motor boards are, by position targets through a stiffness-limited PD.

use crate::model::Model;

/// What the actuator command of `Sim::step` is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Drive {
    /// Joint torques (N·m), clipped by the drive model.
    #[default]
    Torque,
    /// Joint position targets (rad), followed by each joint's PD `kp (q* − q) − kd q̇` evaluated at the
    /// simulator rate, its torque capped at `stiffness · effort_limit`: the NAO's interface (the DCM takes
    /// targets and a stiffness in [0, 1] every cycle; the motor boards close the position loop).
    Position,
}

impl Drive {
    /// The names of the `drive` option, in the order of the variants.
    pub const NAMES: [&'static str; 2] = ["torque", "position"];

    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }
}

/// Drive parameters, the same for every actuated joint. The defaults are NAO-like estimates: the
/// published figures give torque and speed limits, not friction or rotor inertia.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActuatorOptions {
    /// Viscous damping `τ = −d q̇` (N·m·s/rad).
    pub damping: f64,
    /// Coulomb friction magnitude (N·m).
    pub coulomb: f64,
    /// Below this speed (rad/s) Coulomb friction is linear in `q̇` (regularized stiction).
    pub coulomb_velocity: f64,
    /// Reflected rotor inertia added to each joint's diagonal of `M` (kg·m²).
    pub armature: f64,
    /// Clip commanded torques to the model's effort limits.
    pub torque_limits: bool,
    /// Let the available torque fall linearly to zero at the model's velocity limit when the motor
    /// drives in the direction of motion (DC motor line); braking keeps the full limit.
    pub speed_torque: bool,
    /// Torque commands or position targets.
    pub drive: Drive,
    /// The position drive's proportional gain (N·m/rad), used with [`Drive::Position`] only.
    ///
    /// 21.1 N·m/rad: the gain of the HULKs team's MuJoCo model of the NAO, whose position actuators were
    /// fitted to the real robot's joint responses (with ±5 N·m force ranges and 0.045 kg·m² armature
    /// there). At full stiffness a leg joint (effort limit ≈ 3.0–3.35 N·m) reaches its limit at an error
    /// of about 0.15 rad, the head and arms (1.3–1.8 N·m) at about 0.07 rad.
    pub kp: f64,
    /// The position drive's derivative gain (N·m·s/rad), used with [`Drive::Position`] only.
    ///
    /// 1.0 N·m·s/rad: in HULKs' model the only velocity feedback of a joint is its damping, 1.084
    /// N·m·s/rad (MuJoCo's position actuator has none of its own); `kd` plus this drive's passive
    /// `damping` (0.05) gives 1.05, within 3 % of it. With the NAO's link inertias plus this armature the
    /// loop is well damped: damping ratio ≈ 0.7 for the hip pitch and roll (≈ 0.03 kg·m² about the
    /// axis), ≈ 1 or more for the lighter joints.
    pub kd: f64,
}

impl Default for ActuatorOptions {
    fn default() -> Self {
        ActuatorOptions {
            damping: 0.05,
            coulomb: 0.02,
            coulomb_velocity: 0.05,
            armature: 0.005,
            torque_limits: true,
            speed_torque: true,
            drive: Drive::Torque,
            kp: 21.1,
            kd: 1.0,
        }
    }
}

impl ActuatorOptions {
    /// The torque a drive delivers for command `tau` at speed `qd` on coordinate `k`.
    #[inline]
    pub fn saturate(&self, model: &Model, k: usize, tau: f64, qd: f64) -> f64 {
        if !self.torque_limits {
            return tau;
        }
        let mut limit = model.effort_limit[k];
        let vmax = model.velocity_limit[k];
        if self.speed_torque && tau * qd > 0.0 && vmax.is_finite() {
            limit *= (1.0 - qd.abs() / vmax).max(0.0);
        }
        tau.clamp(-limit, limit)
    }

    /// Passive joint torque `−d q̇ − f(q̇)` and its (negated) slope in `q̇`, for implicit integration.
    #[inline]
    pub fn passive(&self, qd: f64) -> (f64, f64) {
        let vs = self.coulomb_velocity.max(1e-9);
        let (friction, slope) = if qd.abs() < vs { (self.coulomb * qd / vs, self.coulomb / vs) } else { (self.coulomb * qd.signum(), 0.0) };
        (-self.damping * qd - friction, self.damping + slope)
    }

    /// The position drive on coordinate `k`, `error = q* − q` from its target at speed `qd`, with
    /// `stiffness`: the delivered torque, to be integrated with the (negated) slope it returns in `q̇`.
    ///
    /// The PD is integrated implicitly, as the passive damping is: `τ = kp (q* − q̄) − kd q̇⁺`, its damping
    /// at the end-of-step speed `q̇⁺` and its spring at the step's midpoint `q̄ = q + dt q̇⁺ / 2` (`q⁺ = q +
    /// dt q̇⁺`). Written at the current `q̇` that is the torque `kp (q* − q − dt q̇ / 2) − kd q̇` plus the
    /// slope `kd + dt kp / 2` that the step adds to `M`'s diagonal. The half weight is the smallest for
    /// which the discrete loop `I ẍ + c ẋ + kp x = 0` is stable at every gain, inertia and time step (its
    /// characteristic polynomial has trace `(2 + h c / I + (θ − 1) ω² h²) / (1 + h c / I + θ ω² h²)` and
    /// determinant `1 / (1 + h c / I + θ ω² h²)`, `ω² = kp / I`, inside the unit circle for all `ω h` iff
    /// `θ ≥ 1/2`), and its numerical damping is half backward Euler's (≈ `ω dt / 4` on the damping ratio).
    /// Saturated — by the stiffness cap `stiffness · effort_limit` or by the motor
    /// ([`ActuatorOptions::saturate`]) — the torque no longer depends on `q̇` and the slope is zero (a zero
    /// cap, stiffness 0, is always saturated: the joint is free, as under a zero torque command).
    #[inline]
    pub fn position_drive(&self, model: &Model, k: usize, dt: f64, error: f64, qd: f64, stiffness: f64) -> (f64, f64) {
        let pd = self.kp * (error - 0.5 * dt * qd) - self.kd * qd;
        // 0 · ∞ (no effort limit) is no torque, not NaN.
        let cap = if stiffness > 0.0 { stiffness * model.effort_limit[k] } else { 0.0 };
        let tau = self.saturate(model, k, pd.clamp(-cap, cap), qd);
        let free = pd.abs() < cap && tau == pd;
        (tau, if free { self.kd + 0.5 * dt * self.kp } else { 0.0 })
    }
}
