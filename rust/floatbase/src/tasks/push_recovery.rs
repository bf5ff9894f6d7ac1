//! Push robustness of the analytic balance controller: a torso push of a given impulse in double support
//! (standing still, COG held) or on one foot (in the balance task's one-foot phase), and the largest
//! impulse survived in a direction, found by bisection.

use super::balance_task::{BalanceTask, BalanceTaskParams, Phase, Side};
use super::closed_loop::{ClosedLoop, Plan, Residual, Stand, TickError};
use super::support::{normal_load, trunk_cos_tilt};
use crate::algorithms::center_of_mass;
use crate::control::BalanceGains;
use crate::model::{Data, Model, ModelError};
use crate::sim::{Sim, SimOptions};
use crate::spatial::Vec3;

/// Where the robot stands when pushed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stance {
    DoubleSupport,
    /// On the left foot, in the balance task.
    SingleSupport,
}

/// One push trial.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PushTrial {
    pub stance: Stance,
    /// World impulse (N·s) applied to the torso over `duration` seconds.
    pub impulse: Vec3,
    pub duration: f64,
    /// Time after the push that the robot must stay up (s).
    pub horizon: f64,
}

/// Whether the robot fell: a body other than a sole touches the ground, or the trunk drops or tilts.
pub fn fallen(sim: &Sim, model: &Model, data: &mut Data, soles: &[Option<usize>; 2]) -> bool {
    let com = center_of_mass(model, data, sim.q());
    fallen_with_com(sim, soles, &com)
}

/// [`fallen`] given the COG of the simulator's configuration.
pub fn fallen_with_com(sim: &Sim, soles: &[Option<usize>; 2], com: &Vec3) -> bool {
    let touching = sim.contacts().iter().any(|c| normal_load(c).is_some() && !soles.contains(&Some(c.contact.geometry)));
    touching || trunk_cos_tilt(sim.q()) < (0.6f64).cos() || com.z < 0.18
}

/// What every push trial starts from: the NAO standing at rest in `options`, the loop of its balance
/// controller, and the names a trial needs (the soles' shapes, the torso's joint).
pub(crate) struct StandingTrial {
    pub sim: Sim,
    pub model: Model,
    pub data: Data,
    pub soles: [Option<usize>; 2],
    pub torso: usize,
    pub dt: f64,
    pub lp: ClosedLoop,
}

pub(crate) fn standing_trial(options: &SimOptions, gains: BalanceGains) -> Result<StandingTrial, ModelError> {
    let mut sim = Sim::new(crate::model::nao::nao(), *options).map_err(|e| ModelError::Invalid(e.to_string()))?;
    sim.reset_standing().map_err(|e| ModelError::Invalid(e.to_string()))?;
    let model = sim.model().clone();
    let data = Data::new(&model);
    let soles = ["l_sole", "r_sole"].map(|n| model.geometries.iter().position(|g| g.name == n));
    let torso = model.joint_id("root_joint")?;
    let dt = sim.options().dt;
    let lp = ClosedLoop::new(&sim, gains)?;
    Ok(StandingTrial { sim, model, data, soles, torso, dt, lp })
}

/// Runs one trial from a fresh standing NAO in `options`; true if it stays up.
pub fn survives(options: &SimOptions, gains: BalanceGains, trial: &PushTrial) -> Result<bool, ModelError> {
    let StandingTrial { mut sim, model, mut data, soles, torso, dt, mut lp } = standing_trial(options, gains)?;
    let params = BalanceTaskParams { sides: vec![Side::Left], ..BalanceTaskParams::default() };
    let mut task = BalanceTask::new(&model, sim.q(), params)?;
    let mut stand = Stand { com: task.initial_com() };
    // Push time: 1 s of standing, or 2 s into the one-foot balance.
    let push_time = match trial.stance {
        Stance::DoubleSupport => 1.0,
        Stance::SingleSupport => {
            let p = &task.params;
            p.start_pause + p.shift_time + p.lift_time + 2.0
        }
    };
    let end = push_time + trial.duration + trial.horizon;
    let ticks = (end / dt).round() as usize;
    let plan: &mut dyn Plan = match trial.stance {
        Stance::DoubleSupport => &mut stand,
        Stance::SingleSupport => &mut task,
    };
    for tick in 0..ticks {
        if tick == (push_time / dt).round() as usize {
            sim.push(torso, trial.impulse, trial.duration).map_err(|e| ModelError::Invalid(e.to_string()))?;
        }
        let t = lp.time();
        match lp.tick(&mut sim, plan, &Residual::default()) {
            Ok(()) => {}
            Err(TickError::Sim(_)) => return Ok(false),
            Err(e) => return Err(ModelError::Invalid(e.to_string())),
        }
        debug_assert!(trial.stance == Stance::DoubleSupport || t < push_time || matches!(lp.phase(), Phase::Balance(_)));
        if fallen(&sim, &model, &mut data, &soles) {
            return Ok(false);
        }
    }
    Ok(true)
}

/// The largest impulse magnitude (N·s) survived along horizontal `direction` (radians from +x), by
/// bisection over `[0, high]` to `tolerance`.
pub fn largest_survived_impulse(options: &SimOptions, gains: BalanceGains, stance: Stance, direction: f64, high: f64, tolerance: f64) -> Result<f64, ModelError> {
    let trial = |j: f64| PushTrial { stance, impulse: Vec3::new(direction.cos(), direction.sin(), 0.0) * j, duration: 0.1, horizon: 3.0 };
    let (mut lo, mut hi) = (0.0, high);
    if survives(options, gains, &trial(hi))? {
        return Ok(hi);
    }
    while hi - lo > tolerance {
        let mid = 0.5 * (lo + hi);
        if survives(options, gains, &trial(mid))? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(lo)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_pushes_are_survived_and_large_ones_are_not() {
        let o = SimOptions::default();
        let g = BalanceGains::default();
        for stance in [Stance::DoubleSupport, Stance::SingleSupport] {
            let t = |j: f64| PushTrial { stance, impulse: Vec3::new(j, 0.0, 0.0), duration: 0.1, horizon: 2.0 };
            assert!(survives(&o, g, &t(0.05)).unwrap(), "{stance:?} small push");
            assert!(!survives(&o, g, &t(5.0)).unwrap(), "{stance:?} huge push");
        }
    }
}

#[cfg(test)]
mod sweep {
    use super::*;

    /// The robustness baseline in 8 directions (run with `--ignored --nocapture`).
    #[test]
    #[ignore]
    fn print_largest_survived_impulses() {
        let o = SimOptions::default();
        for stance in [Stance::DoubleSupport, Stance::SingleSupport] {
            let j: Vec<String> = (0..8)
                .map(|k| {
                    let d = k as f64 * std::f64::consts::FRAC_PI_4;
                    format!("{:.2}", largest_survived_impulse(&o, BalanceGains::default(), stance, d, 4.0, 0.02).unwrap())
                })
                .collect();
            eprintln!("{stance:?}: {}", j.join(" "));
        }
    }
}
