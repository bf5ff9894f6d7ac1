//! floatbase: floating-base rigid-body dynamics, contact simulation and whole-body control for humanoids.
//!
//! The layout follows Pinocchio and MuJoCo: a constant [`model::Model`] and a scratch [`model::Data`];
//! every algorithm is a free function in [`algorithms`] that reads the first and writes the second.

pub mod algorithms;
pub mod contact;
pub mod control;
pub mod envs;
pub mod model;
pub mod rng;
pub mod sim;
pub mod spatial;
pub mod spec;
pub mod tasks;

pub use model::{Data, Model, ModelError};

#[cfg(test)]
pub(crate) mod testing;
