//! Push trials in double support with the capture-point stepping law ([`crate::control::stepping`]) on
//! top of the balance controller: the same trial as [`super::push_recovery::survives`], with `stepping`
//! on or off, and an outcome that records the steps, the feet's clearance, the landing slip and the
//! motion after the last touchdown.

use super::balance_task::Phase;
use super::closed_loop::{Plan, Residual, Stand};
use super::push_recovery::{fallen, standing_trial, PushTrial, Stance, StandingTrial};
use super::support::tilt;
use super::task_plan::{RESUME_PATIENCE, RESUME_SPEED};
use crate::control::stepping::{SteppingLaw, SteppingParams, StepRecord, Vec2};
use crate::spatial::polygon::{polygons_overlap, signed_distance};
use crate::control::{BalanceController, BalanceGains, BalanceTargets};
use crate::model::{Model, ModelError};
use crate::sim::{Sim, SimOptions};
use crate::spatial::Vec3;

/// One logged tick (for plots).
#[derive(Clone, Debug, PartialEq)]
pub struct StepSample {
    pub t: f64,
    pub com: Vec3,
    pub xi: Vec2,
    /// Sole box centres (left, right) and the contact flags.
    pub soles: [Vec2; 2],
    pub footprints: [[Vec2; 4]; 2],
    pub active: [bool; 2],
    /// Sole frame heights (left, right).
    pub sole_z: [f64; 2],
    /// Sole tilts from level (rad) and the vertical ground force on each sole (N).
    pub sole_tilt: [f64; 2],
    pub sole_fz: [f64; 2],
}

/// What happened in a trial.
#[derive(Clone, Debug, PartialEq)]
pub struct PushOutcome {
    pub survived: bool,
    /// Time of the fall, if any.
    pub fell_at: Option<f64>,
    pub steps: Vec<StepRecord>,
    /// Whether the feet's footprints ever overlapped (top view).
    pub feet_overlapped: bool,
    /// Largest horizontal motion (m) of a landed sole's centre between 30 ms after its touchdown and its
    /// next lift-off or the end (0 without steps).
    pub landing_slip: f64,
    /// Base (root) linear speed (m/s) 2 s after the last touchdown, if the trial ran that long.
    pub speed_2s_after: Option<f64>,
    /// Base speed at the end of the trial.
    pub final_speed: f64,
    /// Largest signed distance (m) of the measured capture point outside the double-support polygon of
    /// the initial stance, before the first step (negative: it stayed inside).
    pub max_xi_outside: f64,
    pub log: Vec<StepSample>,
}

/// Standing on both soles with the capture-point stepping law: its targets and flags (it re-anchors the
/// controller when a step starts and at touchdown, and sets its PD gains), fed the vertical ground force
/// on each sole at the start of the tick; or, with stepping off, standing still ([`Stand`]). The plan of
/// the double-support push trials and of `NaoBalance`'s `stepping=True`.
#[derive(Clone, Debug)]
pub struct SteppingPlan {
    pub law: SteppingLaw,
    stepping: bool,
    stand: Stand,
    model: Model,
    /// The soles' collision shapes (left, right).
    soles: [Option<usize>; 2],
    /// Whether the last tick found the robot at rest after a step and its recentre, and restarted the law
    /// (standing, a fresh budget of steps): where the one-leg task starts over (`SteppingParams::recentre`;
    /// without it the task restarts the law at the first rest itself).
    pub rested: bool,
}

impl SteppingPlan {
    /// Standing at `q` (COG `com0`, gravity `g`), stepping with `params`, or standing still with `None`.
    pub fn new(model: &Model, q: &[f64], com0: Vec3, g: f64, params: Option<SteppingParams>) -> Result<SteppingPlan, ModelError> {
        let law = SteppingLaw::new(model, q, com0, g, params.unwrap_or_default())?;
        let soles = ["l_sole", "r_sole"].map(|n| model.geometries.iter().position(|g| g.name == n));
        Ok(SteppingPlan { law, stepping: params.is_some(), stand: Stand { com: com0 }, model: model.clone(), soles, rested: false })
    }

    /// [`SteppingLaw::standing_tick`] at the simulator's state: another plan stands, the law softens the
    /// PD when a sole rocks and says whether to step now.
    pub fn standing_tick(&mut self, t: f64, sim: &Sim, ctrl: &mut BalanceController) -> bool {
        self.law.standing_tick(&self.model, t, sim.q(), sim.v(), ctrl)
    }

    /// The vertical ground force on each sole (N) in the simulator's contacts.
    pub fn sole_forces(&self, sim: &Sim) -> [f64; 2] {
        let mut fz = [0.0; 2];
        for c in sim.contacts() {
            for k in 0..2 {
                if self.soles[k] == Some(c.contact.geometry) {
                    fz[k] += c.force.z;
                }
            }
        }
        fz
    }
}

impl Plan for SteppingPlan {
    fn plan(&mut self, t: f64, sim: &Sim, ctrl: &mut BalanceController, out: &mut BalanceTargets) -> (Phase, [bool; 2]) {
        if !self.stepping {
            return self.stand.plan(t, sim, ctrl, out);
        }
        self.rested = false;
        if self.law.params.recentre && self.law.settled(t, RESUME_SPEED, RESUME_PATIENCE) {
            // At rest after a step (as of the last tick): the IK re-anchored where the soles now lie and
            // the COG brought to the settle goal; at rest again, standing with a fresh budget of steps.
            if self.law.recentred() {
                self.law.restart(ctrl);
                self.rested = true;
            } else {
                self.law.recentre(&self.model, t, sim.q(), sim.v(), ctrl);
            }
        }
        let fz = self.sole_forces(sim);
        let flags = self.law.update(&self.model, t, sim.q(), sim.v(), fz, ctrl, out);
        // A step the restarted law took at once is not a rest.
        self.rested &= self.law.swinging().is_none();
        (Phase::Pause, flags)
    }
}

/// Runs one double-support push trial (stepping on or off) from a fresh standing NAO; `record` keeps a
/// log every 10 ms.
pub fn run_push(options: &SimOptions, gains: BalanceGains, trial: &PushTrial, stepping: Option<SteppingParams>, record: bool) -> Result<PushOutcome, ModelError> {
    if trial.stance != Stance::DoubleSupport {
        return Err(ModelError::Invalid("stepping push trials are in double support".into()));
    }
    let StandingTrial { mut sim, model, mut data, soles, torso, dt, mut lp } = standing_trial(options, gains)?;
    let com0 = crate::algorithms::center_of_mass(&model, &mut data, sim.q());
    let g = options.gravity.norm();
    let mut plan = SteppingPlan::new(&model, sim.q(), com0, g, stepping)?;
    let push_time = 1.0;
    let end = push_time + trial.duration + trial.horizon;
    let ticks = (end / dt).round() as usize;
    let mut out = PushOutcome { survived: true, fell_at: None, steps: vec![], feet_overlapped: false, landing_slip: 0.0, speed_2s_after: None, final_speed: 0.0, max_xi_outside: f64::NEG_INFINITY, log: vec![] };
    let poly0 = {
        let poses = plan.law.sole_poses(&model, sim.q());
        plan.law.support_polygon(&poses, [true, true])
    };
    // Reference sole centres for the slip measure: set 30 ms after a touchdown (or at the start).
    let mut anchor: [Option<Vec2>; 2] = [None, None];
    let mut last_touchdown: Option<f64> = None;
    let mut n_steps_seen = 0;
    for tick in 0..ticks {
        let t = lp.time();
        if tick == (push_time / dt).round() as usize {
            sim.push(torso, trial.impulse, trial.duration).map_err(|e| ModelError::Invalid(e.to_string()))?;
        }
        let law = &mut plan.law;
        if law.steps.is_empty() {
            let (_, _, xi) = law.measure(&model, sim.q(), sim.v());
            out.max_xi_outside = out.max_xi_outside.max(signed_distance(&poly0, &xi));
        }
        let fz = plan.sole_forces(&sim);
        lp.command(&sim, &mut plan, &Residual::default()).map_err(|e| ModelError::Invalid(e.to_string()))?;
        let (law, flags) = (&mut plan.law, lp.active());
        // Geometry and slip, at the measured state (the simulator's step comes after).
        let q = sim.q().to_vec();
        let poses = law.sole_poses(&model, &q);
        let fp = [law.footprint(&poses[0], 0.0), law.footprint(&poses[1], 0.0)];
        if polygons_overlap(&fp[0], &fp[1]) {
            out.feet_overlapped = true;
        }
        if law.steps.len() != n_steps_seen {
            // A new step: its swing foot's anchor is released.
            n_steps_seen = law.steps.len();
            anchor[law.steps[n_steps_seen - 1].swing] = None;
        }
        if let Some(rec) = law.steps.last() {
            if let Some(td) = rec.touchdown_time {
                last_touchdown = Some(td);
                if t >= td + 0.03 && anchor[rec.swing].is_none() {
                    anchor[rec.swing] = Some(law.sole_centre(&poses[rec.swing]));
                }
            }
        }
        for k in 0..2 {
            if let (true, Some(a)) = (flags[k], anchor[k]) {
                out.landing_slip = out.landing_slip.max((law.sole_centre(&poses[k]) - a).norm());
            }
        }
        if record && tick % 10 == 0 {
            let (c, _, xi) = law.measure(&model, &q, sim.v());
            let [f0, f1] = fp;
            out.log.push(StepSample { t, com: c, xi, soles: [law.sole_centre(&poses[0]), law.sole_centre(&poses[1])], footprints: [f0, f1], active: flags, sole_z: [poses[0].trans.z, poses[1].trans.z], sole_tilt: [0, 1].map(|k| tilt(&poses[k].rot)), sole_fz: fz });
        }
        let speed = Vec3::new(sim.v()[0], sim.v()[1], sim.v()[2]).norm();
        if let Some(td) = last_touchdown {
            if out.speed_2s_after.is_none() && t >= td + 2.0 {
                out.speed_2s_after = Some(speed);
            }
        }
        out.final_speed = speed;
        if lp.advance(&mut sim).is_err() || fallen(&sim, &model, &mut data, &soles) {
            out.survived = false;
            out.fell_at = Some(t);
            break;
        }
    }
    out.steps = plan.law.steps.clone();
    Ok(out)
}

/// [`super::survives`] with the stepping law on (`stepping = true`, default parameters) or off (the same
/// trial as `survives`). Stepping is for double support only.
pub fn survives_with(options: &SimOptions, gains: BalanceGains, trial: &PushTrial, stepping: bool) -> Result<bool, ModelError> {
    if !stepping {
        return super::push_recovery::survives(options, gains, trial);
    }
    Ok(run_push(options, gains, trial, Some(SteppingParams::default()), false)?.survived)
}

/// [`super::largest_survived_impulse`] with the stepping option.
pub fn largest_survived_impulse_with(options: &SimOptions, gains: BalanceGains, stance: Stance, direction: f64, high: f64, tolerance: f64, stepping: bool) -> Result<f64, ModelError> {
    if stepping && stance != Stance::DoubleSupport {
        return Err(ModelError::Invalid("stepping push trials are in double support".into()));
    }
    let trial = |j: f64| PushTrial { stance, impulse: Vec3::new(direction.cos(), direction.sin(), 0.0) * j, duration: 0.1, horizon: 3.0 };
    let (mut lo, mut hi) = (0.0, high);
    if survives_with(options, gains, &trial(hi), stepping)? {
        return Ok(hi);
    }
    while hi - lo > tolerance {
        let mid = 0.5 * (lo + hi);
        if survives_with(options, gains, &trial(mid), stepping)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(lo)
}
