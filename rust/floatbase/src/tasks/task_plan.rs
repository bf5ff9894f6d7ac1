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
}

impl TaskPlan {
    /// The task `params` for `model` standing at `q` (COG `com0`, gravity `g` in m/s²), stepping with
    /// `stepping` if given.
    pub fn new(model: &Model, q: &[f64], com0: Vec3, g: f64, params: BalanceTaskParams, stepping: Option<SteppingParams>) -> Result<TaskPlan, ModelError> {
        let stepping = match stepping {
            Some(p) => Some(Box::new(SteppingPlan::new(model, q, com0, g, Some(p))?)),
            None => None,
        };
        Ok(TaskPlan { task: BalanceTask::new(model, q, params)?, origin: 0.0, stepping, recovering: false, restarts: 0 })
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

    /// The task's COG target over the stance foot.
    pub fn stance_com(&self, side: Side) -> Vec3 {
        self.task.stance_com(side)
    }
}

/// Both soles held down in this phase of the task.
fn double_support(phase: Phase) -> bool {
    matches!(phase, Phase::Pause | Phase::Shift(_) | Phase::Settle(_) | Phase::ShiftBack(_) | Phase::Done)
}

impl Plan for TaskPlan {
    fn plan(&mut self, t: f64, sim: &Sim, ctrl: &mut BalanceController, out: &mut BalanceTargets) -> (Phase, [bool; 2]) {
        let Some(stepping) = self.stepping.as_deref_mut() else {
            return self.task.targets_into(&ctrl.model, t - self.origin, &ctrl.ik.q_des, out);
        };
        if !self.recovering {
            let phase = self.task.phase_at(t - self.origin).0;
            let step = if double_support(phase) {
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
        if stepping.law.settled(t, RESUME_SPEED) {
            // At rest on both feet: the task starts over from the pose the IK holds (anchored at the landing).
            let com = stepping.law.stand_com;
            stepping.law.restart(ctrl, com);
            let params = self.task.params.clone();
            self.task = BalanceTask::new(&ctrl.model, &ctrl.ik.q_des, params).expect("the task was built on this model before");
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
