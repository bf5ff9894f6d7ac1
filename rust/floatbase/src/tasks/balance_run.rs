//! Running the balance task in the simulator with the balance controller, and what a run shows.

use super::balance_task::{BalanceTask, BalanceTaskParams, Phase};
use crate::algorithms::{center_of_mass, frame_placement};
use crate::control::{BalanceController, BalanceGains, ContactSet};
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

/// Counter-clockwise convex hull (Andrew's monotone chain).
pub fn convex_hull(mut p: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    let mut hull = Vec::new();
    convex_hull_into(&mut p, &mut hull);
    hull
}

/// [`convex_hull`] of `points` (sorted and deduplicated in place) into `hull`, allocating nothing when
/// `hull` has the capacity (at most `points.len() + 1` entries are used).
pub fn convex_hull_into(points: &mut Vec<[f64; 2]>, hull: &mut Vec<[f64; 2]>) {
    hull.clear();
    // Unstable sort (no buffer): points equal under this order are bit-identical, and dedup drops them.
    points.sort_unstable_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    points.dedup();
    let p = &points[..];
    if p.len() < 3 {
        hull.extend_from_slice(p);
        return;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    for pass in 0..2 {
        let start = hull.len();
        for i in 0..p.len() {
            let q = if pass == 0 { p[i] } else { p[p.len() - 1 - i] };
            while hull.len() >= start + 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0 {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
}

/// Signed distance from `x` to the edge of a counter-clockwise convex polygon (> 0 inside).
pub fn polygon_margin(hull: &[[f64; 2]], x: [f64; 2]) -> f64 {
    if hull.len() < 3 {
        return f64::NEG_INFINITY;
    }
    let mut m = f64::INFINITY;
    for i in 0..hull.len() {
        let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let len = (ex * ex + ey * ey).sqrt();
        m = m.min((ex * (x[1] - a[1]) - ey * (x[0] - a[0])) / len);
    }
    m
}

/// Runs the task from the simulator's current (standing) state; a sample every `log_every` ticks.
pub fn run_balance_task(sim: &mut Sim, params: BalanceTaskParams, gains: BalanceGains, log_every: usize) -> Result<BalanceReport, ModelError> {
    if sim.options().actuators.drive != crate::sim::Drive::Torque {
        return Err(ModelError::Invalid("the balance controller commands joint torques: it needs a simulator with drive='torque'".into()));
    }
    let model = sim.model().clone();
    let mut task = BalanceTask::new(&model, sim.q(), params)?;
    let mut ctrl = BalanceController::new(model.clone(), ContactSet::nao_feet(&model)?, sim.q(), gains);
    let mut data = Data::new(&model);
    let soles = [model.frame_id("l_sole")?, model.frame_id("r_sole")?];
    let sole_geoms = ["l_sole", "r_sole"].map(|n| model.geometries.iter().position(|g| g.name == n));
    let dt = sim.options().dt;
    let limits: Vec<f64> = sim.actuated_dofs().iter().map(|&k| model.effort_limit[k]).collect();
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
    let ticks = (task.duration() / dt).round() as usize;
    for tick in 0..ticks {
        let t = tick as f64 * dt;
        let (phase, targets, flags) = task.targets(&model, t, &ctrl.ik.q_des);
        ctrl.contacts.active.copy_from_slice(&flags);
        let tau = ctrl.compute(sim.q(), sim.v(), &targets, dt).tau.clone();
        for (x, l) in tau.iter().zip(&limits) {
            report.max_torque_ratio = report.max_torque_ratio.max(x.abs() / l);
        }
        if let Err(e) = sim.step(tau.as_slice()) {
            report.failure = Some(match e {
                SimError::Diverged { time } => format!("diverged at {time} s"),
                other => other.to_string(),
            });
            return Ok(report);
        }
        // Loaded soles and the support polygon.
        let mut force = [0.0; 2];
        let mut points = Vec::new();
        let mut other_contact = false;
        for c in sim.contacts() {
            let fn_ = c.force.dot(&c.normal);
            if fn_ <= 1e-3 {
                continue;
            }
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
        let hull = convex_hull(points);
        let margin = polygon_margin(&hull, [com.x, com.y]);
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
            report.samples.push(Sample { time: t + dt, phase, com, com_target: targets.com, com_margin: margin, support: hull, sole_force: force, tau: tau.as_slice().to_vec(), soles: sole_pos, q });
        }
    }
    report.completed = true;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::nao::nao;
    use crate::sim::SimOptions;

    #[test]
    fn hull_and_margin() {
        let h = convex_hull(vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.5]]);
        assert_eq!(h.len(), 4);
        assert!((polygon_margin(&h, [0.5, 0.5]) - 0.5).abs() < 1e-12);
        assert!((polygon_margin(&h, [1.5, 0.5]) + 0.5).abs() < 1e-12);
    }

    #[test]
    fn the_nao_completes_the_balance_task_on_both_feet() {
        let mut sim = Sim::new(nao(), SimOptions::default()).unwrap();
        sim.reset_standing().unwrap();
        let r = run_balance_task(&mut sim, BalanceTaskParams::default(), BalanceGains::default(), 100).unwrap();
        eprintln!(
            "completed {} failure {:?} single {:?} margin {:.4} slip {:.2e} torque ratio {:.2} com err {:.2e}",
            r.completed, r.failure, r.single_support_time, r.min_com_margin, r.max_stance_slip, r.max_torque_ratio, r.max_com_error
        );
        assert!(r.completed, "{:?}", r.failure);
        assert!(r.single_support_time.iter().all(|t| *t >= 10.0));
        assert!(r.min_com_margin > 0.0 && r.max_stance_slip < 2e-3 && r.max_torque_ratio <= 0.8, "{}", r.max_torque_ratio);
    }
}
