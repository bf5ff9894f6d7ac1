//! The rigid-body algorithms, one per file, each a free function `f(&model, &mut data, ...)` that
//! allocates nothing. Inputs are `q` (`nq`), `v`, `a`, `tau` (`nv`) as slices; results land in [`Data`].
//!
//! [`Data`]: crate::model::Data

pub mod aba;
pub mod all_terms;
pub mod cholesky;
pub mod com;
pub mod configuration;
pub mod crba;
pub mod frames;
pub mod jacobian;
pub mod kinematics;
pub mod momentum;
pub mod rnea;

pub use aba::aba;
pub use all_terms::{compute_all_terms, compute_all_terms_with_drift};
pub use com::{center_of_mass, com_jacobian};
pub use configuration::{difference, integrate, random_configuration};
pub use crba::crba;
pub use frames::{frame_placement, update_frame_placements};
pub use jacobian::{compute_joint_jacobians, frame_jacobian, frame_jacobian_drift, get_frame_drift, get_frame_jacobian, ReferenceFrame};
pub use kinematics::{forward_kinematics, forward_kinematics_vel};
pub use momentum::world_momentum;
pub use rnea::{nonlinear_effects, rnea};
