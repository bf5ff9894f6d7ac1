//! The balance task as a loop's plan, with capture-point steps in its double-support phases:
//! `NaoOneLeg`'s plan, and its `stepping=True`.
//!
//! While both soles are down (the task's pause and COG shift, and after a put-down its settle and shift
//! back), a push that carries the capture point out of the feet's polygon by more than the stepping law's
//! trigger margin hands the loop to the stepping law ([`crate::control::stepping`]): it steps, lands and
//! settles in double support, as it does standing in `NaoBalance`. Once the COG has come to rest the task
//! starts over from the pose the robot stands in — its pause, its shift onto the stance foot where that
//! foot now is, its lift — on the loop's clock from then on. On one foot (the lift, the balance, the
//! put-down) there is no step: a step with the lifted foot is the task failed, as without stepping.

use super::balance_task::{BalanceTask, BalanceTaskParams, Phase, Side};
use super::closed_loop::Plan;
use super::push_stepping::SteppingPlan;
use crate::control::stepping::SteppingParams;
use crate::control::{BalanceController, BalanceTargets};
use crate::model::{Model, ModelError};
use crate::sim::Sim;
use crate::spatial::Vec3;

/// The COG's horizontal speed (m/s) below which the robot, its step's settle over, counts as at rest and
/// the task starts over (the "stands still" figure for the base is 1 cm/s; the COG's is looser,
/// so that the sway of a randomised robot does not hold the task back).
pub const RESUME_SPEED: f64 = 0.02;

/// The longest the task waits (s) for that rest once a step's settle is over: then it starts over anyway
/// (a robot still swaying falls or stands in the task, rather than idle in the pause to the episode's end).
pub const RESUME_PATIENCE: f64 = 2.0;

/// The balance task as a loop's plan, stepping in its double-support phases when a push demands it (with
/// a stepping law), or exactly [`BalanceTask`]'s plan (without).
#[derive(Clone, Debug)]
pub struct TaskPlan {
    /// The task as it runs now (rebuilt, at the pose the robot stands in, after each step).
    pub task: BalanceTask,
    /// The loop time (s) the task (re)started at: its own clock reads `t - origin`.
    pub origin: f64,
    /// The stepping law (with the soles' shapes, for the ground forces it reads), if it steps.
    pub stepping: Option<Box<SteppingPlan>>,
    /// Whether the stepping law has the loop (from a step's start until the robot is at rest again).
    recovering: bool,
    /// How many times the task started over.
    pub restarts: usize,
    /// The shoulder rolls (left, right) of the pose the task first started from.
    arm_rest: [f64; 2],
}

impl TaskPlan {
    /// The task `params` for `model` standing at `q` (COG `com0`, gravity `g` in m/s²), stepping with
    /// `stepping` if given.
    pub fn new(model: &Model, q: &[f64], com0: Vec3, g: f64, params: BalanceTaskParams, stepping: Option<SteppingParams>) -> Result<TaskPlan, ModelError> {
        let stepping = match stepping {
            Some(p) => Some(Box::new(SteppingPlan::new(model, q, com0, g, Some(p))?)),
            None => None,
        };
        let task = BalanceTask::new(model, q, params)?;
        let arm_rest = task.shoulder_rolls(q);
        Ok(TaskPlan { task, origin: 0.0, stepping, recovering: false, restarts: 0, arm_rest })
    }

    /// Whether the stepping law has the loop (a step, or the settle after it).
    pub fn recovering(&self) -> bool {
        self.recovering
    }

    /// The task's phase at loop time `t`: the pause while the stepping law has the loop.
    pub fn phase_at(&self, t: f64) -> Phase {
        if self.recovering {
            Phase::Pause
        } else {
            self.task.phase_at(t - self.origin).0
        }
    }

    /// How far through its phase loop time `t` is, in [0, 1] (0 while the stepping law has the loop).
    pub fn phase_progress(&self, t: f64) -> f64 {
        if self.recovering {
            0.0
        } else {
            self.task.phase_progress(t - self.origin)
        }
    }

    /// The COG target standing on both feet, where it is not the episode's first: the stepping law's while
    /// it has the loop, the restarted task's own after it started over (`None` before any step).
    pub fn stand_com(&self) -> Option<Vec3> {
        match (&self.stepping, self.recovering) {
            (Some(s), true) => Some(s.law.stand_com),
            _ if self.restarts > 0 => Some(self.task.initial_com()),
            _ => None,
        }
    }

    /// The task's COG target over the stance foot.
    pub fn stance_com(&self, side: Side) -> Vec3 {
        self.task.stance_com(side)
    }
}

impl Plan for TaskPlan {
    fn plan(&mut self, t: f64, sim: &Sim, ctrl: &mut BalanceController, out: &mut BalanceTargets) -> (Phase, [bool; 2]) {
        let Some(stepping) = self.stepping.as_deref_mut() else {
            return self.task.targets_into(&ctrl.model, t - self.origin, &ctrl.ik.q_des, out);
        };
        if !self.recovering {
            let phase = self.task.phase_at(t - self.origin).0;
            let step = if phase.single_support().is_none() {
                // Both soles down: the law's standing feedback, and its trigger.
                stepping.standing_tick(t, sim, ctrl)
            } else {
                stepping.law.restore_gains(ctrl);
                false
            };
            if !step {
                return self.task.targets_into(&ctrl.model, t - self.origin, &ctrl.ik.q_des, out);
            }
            // The law starts its step at this tick (it measures the same state and takes the same decision).
            self.recovering = true;
        }
        let (phase, flags) = stepping.plan(t, sim, ctrl, out);
        // At rest on both feet, the law restarted: the task starts over from the pose the IK holds
        // (re-anchored at rest, the COG at the settle goal: `SteppingLaw::recentre`; without the recentre,
        // anchored at the landing).
        let rested = if stepping.law.params.recentre {
            stepping.rested
        } else if stepping.law.settled(t, RESUME_SPEED, RESUME_PATIENCE) {
            stepping.law.restart(ctrl);
            true
        } else {
            false
        };
        if rested {
            let params = self.task.params.clone();
            self.task = BalanceTask::new(&ctrl.model, &ctrl.ik.q_des, params).expect("the task was built on this model before");
            // The re-anchored pose may hold the arm part raised (a step in the shift): the new shift raises
            // it to where the first one did, not by the abduction again.
            self.task.set_arm_rest(self.arm_rest);
            self.origin = t;
            self.recovering = false;
            self.restarts += 1;
        }
        (phase, flags)
    }

    fn phase_at(&self, t: f64) -> Phase {
        TaskPlan::phase_at(self, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::nao::{nao, standing_configuration};

    #[test]
    fn a_task_started_over_with_the_arm_part_raised_raises_it_to_where_the_first_did() {
        // The shift's last instant: the stance (left) shoulder roll's target is the standing pose's plus
        // the abduction; from a pose with that arm already 0.5 rad up, the task with the first pose's rest
        // aims at the same angle, the task without it 0.5 rad beyond.
        let model = nao();
        let q0 = standing_configuration(&model);
        let params = BalanceTaskParams { sides: vec![Side::Left], ..BalanceTaskParams::default() };
        let end_of_shift = params.start_pause + params.shift_time - 1e-6;
        let shoulder = |task: &mut BalanceTask, q: &[f64]| {
            let dof = model.joints[model.joint_id("LShoulderRoll").unwrap()].idx_v;
            task.targets_into(&model, params.start_pause + 0.01, q, &mut BalanceTargets::default());
            let mut out = BalanceTargets::default();
            task.targets_into(&model, end_of_shift, q, &mut out);
            out.joints.iter().find(|(d, _, _)| *d == dof).unwrap().1
        };
        let mut first = BalanceTask::new(&model, &q0, params.clone()).unwrap();
        let rest = first.shoulder_rolls(&q0);
        let goal = shoulder(&mut first, &q0);
        assert!((goal - (rest[0] + params.arm_abduction)).abs() < 1e-9, "{goal} {rest:?}");
        let mut raised = q0.clone();
        let iq = model.joints[model.joint_id("LShoulderRoll").unwrap()].idx_q;
        raised[iq] += 0.5;
        let mut again = BalanceTask::new(&model, &raised, params.clone()).unwrap();
        assert!((shoulder(&mut again, &raised) - (goal + 0.5)).abs() < 1e-9);
        let mut restarted = BalanceTask::new(&model, &raised, params.clone()).unwrap();
        restarted.set_arm_rest(rest);
        assert!((shoulder(&mut restarted, &raised) - goal).abs() < 1e-9);
    }
}
