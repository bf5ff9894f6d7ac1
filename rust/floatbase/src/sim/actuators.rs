//! The joint drives: torque saturation with a DC-motor torque–speed line, viscous damping, regularized
//! Coulomb friction and reflected rotor inertia (armature).

use crate::model::Model;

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
    /// Position-servo gains of the drives (N·m/rad, N·m·s/rad): the delivered command is
    /// `τ + kp (q* − q) − kd q̇` toward the targets set with `Sim::set_targets`; zero by default (torque
    /// control), as NAO's own joint loop is a position servo.
    pub kp: f64,
    pub kd: f64,
}

impl Default for ActuatorOptions {
    fn default() -> Self {
        ActuatorOptions { damping: 0.05, coulomb: 0.02, coulomb_velocity: 0.05, armature: 0.005, torque_limits: true, speed_torque: true, kp: 0.0, kd: 0.0 }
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
}
