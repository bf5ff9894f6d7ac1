//! Running the balance task in the simulator with the balance controller, and what a run shows.

use super::balance_task::{BalanceTask, BalanceTaskParams, Phase};
use super::closed_loop::{ClosedLoop, Residual, TickError};
use super::support::{normal_load, SupportPolygon};
use crate::algorithms::{center_of_mass, frame_placement};
use crate::control::BalanceGains;
use crate::model::{Data, ModelError};
use crate::sim::{Sim, SimError};
use crate::spatial::Vec3;

/// One logged sample (every `log_every` ticks).
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    pub time: f64,
    pub phase: Phase,
    pub com: Vec3,
    pub com_target: Vec3,
    /// Signed distance (m) of the COG's ground projection to the support polygon's edge (> 0 inside).
    pub com_margin: f64,
    /// The support polygon (convex hull of the loaded contact points, ground plane x, y).
    pub support: Vec<[f64; 2]>,
    /// Normal force on each sole (N).
    pub sole_force: [f64; 2],
    pub tau: Vec<f64>,
    pub soles: [Vec3; 2],
    /// The simulator's configuration (`nq`), for drawing the robot.
    pub q: Vec<f64>,
}

/// What a run shows.
#[derive(Clone, Debug, PartialEq)]
pub struct BalanceReport {
    pub completed: bool,
    pub duration: f64,
    /// Time with exactly one sole loaded, per side (s).
    pub single_support_time: [f64; 2],
    /// Smallest COG margin to the support polygon over the run (m, > 0: always inside).
    pub min_com_margin: f64,
    /// Largest horizontal slip of a loaded stance sole during a single-support period (m).
    pub max_stance_slip: f64,
    /// Largest |τ| / limit over the run.
    pub max_torque_ratio: f64,
    /// Largest COG tracking error (m).
    pub max_com_error: f64,
    pub samples: Vec<Sample>,
    pub failure: Option<String>,
}

/// Runs the task from the simulator's current (standing) state; a sample every `log_every` ticks. With
/// position drives the law runs every 10 ms and commands targets (see [`ClosedLoop`]).
pub fn run_balance_task(sim: &mut Sim, params: BalanceTaskParams, gains: BalanceGains, log_every: usize) -> Result<BalanceReport, ModelError> {
    let model = sim.model().clone();
    let mut task = BalanceTask::new(&model, sim.q(), params)?;
    let mut lp = ClosedLoop::new(sim, gains)?;
    let mut data = Data::new(&model);
    let soles = [model.frame_id("l_sole")?, model.frame_id("r_sole")?];
    let sole_geoms = ["l_sole", "r_sole"].map(|n| model.geometries.iter().position(|g| g.name == n));
    let dt = sim.options().dt;
    let mut report = BalanceReport {
        completed: false,
        duration: task.duration(),
        single_support_time: [0.0; 2],
        min_com_margin: f64::INFINITY,
        max_stance_slip: 0.0,
        max_torque_ratio: 0.0,
        max_com_error: 0.0,
        samples: Vec::new(),
        failure: None,
    };
    let mut stance_anchor: Option<(usize, Vec3)> = None;
    let mut support = SupportPolygon::default();
    let mut points: Vec<[f64; 2]> = Vec::new();
    let ticks = (task.duration() / dt).round() as usize;
    for tick in 0..ticks {
        let t = lp.time();
        let result = lp.tick(sim, &mut task, &Residual::default());
        // The controller's torques (the drives are ideal: what the simulator was given); with position
        // drives the torques they delivered.
        let tau = match sim.options().actuators.drive {
            crate::sim::Drive::Torque => lp.ctrl.last.tau.as_slice(),
            crate::sim::Drive::Position => sim.drive_torques(),
        };
        for (x, l) in tau.iter().zip(lp.effort_limits()) {
            report.max_torque_ratio = report.max_torque_ratio.max(x.abs() / l);
        }
        match result {
            Ok(()) => {}
            Err(TickError::Sim(e)) => {
                report.failure = Some(match e {
                    SimError::Diverged { time } => format!("diverged at {time} s"),
                    other => other.to_string(),
                });
                return Ok(report);
            }
            Err(e) => return Err(ModelError::Invalid(e.to_string())),
        }
        let (phase, targets) = (lp.phase(), lp.targets());
        // Loaded soles and the support polygon.
        let mut force = [0.0; 2];
        let mut other_contact = false;
        points.clear();
        for c in sim.contacts() {
            let Some(fn_) = normal_load(c) else { continue };
            match sole_geoms.iter().position(|g| *g == Some(c.contact.geometry)) {
                Some(side) => {
                    force[side] += fn_;
                    points.push([c.contact.point.x, c.contact.point.y]);
                }
                None => other_contact = true,
            }
        }
        let q = sim.q().to_vec();
        let com = center_of_mass(&model, &mut data, &q);
        support.from_points(points.iter().copied());
        let margin = support.margin([com.x, com.y]);
        report.min_com_margin = report.min_com_margin.min(margin);
        report.max_com_error = report.max_com_error.max((com - targets.com).norm());
        let loaded = [force[0] > 0.5, force[1] > 0.5];
        if loaded[0] != loaded[1] {
            report.single_support_time[if loaded[0] { 0 } else { 1 }] += dt;
        }
        let sole_pos = soles.map(|f| frame_placement(&model, &mut data, &q, f).trans);
        match phase.single_support() {
            Some(side) => {
                let k = side.index();
                let anchor = *stance_anchor.get_or_insert((k, sole_pos[k]));
                let slip = (sole_pos[k] - anchor.1).xy().norm();
                report.max_stance_slip = report.max_stance_slip.max(slip);
            }
            None => stance_anchor = None,
        }
        if other_contact || com.z < 0.15 {
            report.failure = Some(format!("fell at {t:.3} s ({})", phase.name()));
            return Ok(report);
        }
        if tick % log_every == 0 {
            let sample = Sample { time: t + dt, phase, com, com_target: targets.com, com_margin: margin, support: support.hull().to_vec(), sole_force: force, tau: tau.to_vec(), soles: sole_pos, q };
            report.samples.push(sample);
        }
    }
    report.completed = true;
    Ok(report)
}

// Tested through the bindings: tests/test_control_tasks.py runs the whole task (36 s) and checks its
// figures, samples and phases (one run of it, not two).
