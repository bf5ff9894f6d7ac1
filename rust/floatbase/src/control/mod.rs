//! The model-based controllers of the lecture (CS545, floating-base control), in floatbase's coordinate
//! order `v = [base (6); joints (n)]` with the selection matrix `S = [0 I_n]` (`Sᵀτ` acts on the joints):
//! operational space control, floating-base inverse dynamics (the force-measurement law and the QR law
//! of Mistry, Buchli & Schaal, ICRA 2010), COG inverse kinematics, and the balance controller.

pub mod actuation;
pub mod balance;
pub mod cog_ik;
pub mod contacts;
pub mod householder;
pub mod ik_tape;
pub mod inverse_dynamics;
pub mod min_jerk;
pub mod osc;
pub(crate) mod workspace;

pub use balance::{BalanceController, BalanceGains, BalanceTargets, ControlError, ControlInputs, InverseDynamicsLaw};
pub use cog_ik::{CogIk, FrameRow, JointRow};
pub use contacts::ContactSet;
pub use ik_tape::IkTape;
pub use actuation::Reduction;
pub use min_jerk::min_jerk;
pub use inverse_dynamics::{distribute_internal_forces, force_law, project_consistent, project_keeping_couplings, qr_law, ContactQr, IdSolution};
pub mod stepping;
pub use stepping::{SteppingLaw, SteppingParams, StepRecord};
