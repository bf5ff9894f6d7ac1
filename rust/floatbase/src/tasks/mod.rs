//! Tasks built on the controllers: the SL balance task and its trajectory generator, the closed loop
//! that runs a plan through the balance controller in the simulator, and the support polygon.

pub mod balance_run;
pub mod balance_task;
pub mod closed_loop;
mod kwargs;
pub mod push_recovery;
pub mod support;

pub use balance_run::{run_balance_task, BalanceReport, Sample};
pub use balance_task::{BalanceTask, BalanceTaskParams, Phase, Side, MAX_ARM_ABDUCTION, MAX_LIFT_ROLL};
pub use closed_loop::{ClosedLoop, Drives, LoopLaw, Plan, Residual, Stand, TickError};
pub use support::{convex_hull, convex_hull_into, polygon_margin, SupportPolygon};
pub use kwargs::{BalanceGainsKwargs, BalanceTaskKwargs};
pub use crate::control::min_jerk;
pub use push_recovery::{largest_survived_impulse, survives, PushTrial, Stance};
pub mod push_stepping;
pub use push_stepping::{largest_survived_impulse_with, run_push, survives_with, PushOutcome, SteppingPlan};
pub mod task_plan;
pub use task_plan::TaskPlan;
