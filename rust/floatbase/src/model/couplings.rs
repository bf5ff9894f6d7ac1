//! Joint couplings declared with a model: two one-dof joints driven by one motor, their coordinates held
//! in a fixed ratio `q_s = m q_p + o` (the URDF's `<mimic>`, MuJoCo's joint equality). The NAO's
//! `LHipYawPitch` and `RHipYawPitch` are one motor (Aldebaran: the two "share the same motor", commands
//! to `LHipYawPitch` take priority): `RHipYawPitch` is the secondary of `LHipYawPitch`.
//!
//! The kinematic tree and the dynamics algorithms ignore couplings (they stay those Pinocchio computes for
//! the same tree); the simulator enforces a coupling as an exact joint-equality constraint and the
//! controllers read it as a constraint row. A coupled pair has one actuator, on the primary: the actuation
//! matrix `B` (`nv × nu`, `τ = B u`) has a unit column per actuated coordinate, none for a secondary.

use super::{JointKind, Model, ModelError};

/// `q[secondary] = multiplier · q[primary] + offset` (coordinates of two one-dof joints).
#[derive(Clone, Debug, PartialEq)]
pub struct JointCoupling {
    /// Joint ids.
    pub primary: usize,
    pub secondary: usize,
    pub multiplier: f64,
    pub offset: f64,
}

impl JointCoupling {
    /// Velocity coordinates `(primary, secondary)`.
    pub fn dofs(&self, model: &Model) -> (usize, usize) {
        (model.joints[self.primary].idx_v, model.joints[self.secondary].idx_v)
    }
    /// Configuration coordinates `(primary, secondary)`.
    pub fn coordinates(&self, model: &Model) -> (usize, usize) {
        (model.joints[self.primary].idx_q, model.joints[self.secondary].idx_q)
    }
    /// The constraint's value `q_s − m q_p − o` at `q`.
    pub fn violation(&self, model: &Model, q: &[f64]) -> f64 {
        let (p, s) = self.coordinates(model);
        q[s] - self.multiplier * q[p] - self.offset
    }
}

impl Model {
    /// Couples joint `secondary` to joint `primary`: `q_s = multiplier · q_p + offset`. Both must be
    /// one-dof (revolute or prismatic) joints; a joint is the secondary of at most one coupling and a
    /// secondary is nobody's primary.
    pub fn declare_coupling(&mut self, primary: &str, secondary: &str, multiplier: f64, offset: f64) -> Result<(), ModelError> {
        let (p, s) = (self.joint_id(primary)?, self.joint_id(secondary)?);
        for (name, j) in [(primary, p), (secondary, s)] {
            if !matches!(self.joints[j].kind, JointKind::Revolute(_) | JointKind::Prismatic(_)) {
                return Err(ModelError::Invalid(format!("coupling: joint '{name}' is not a one-dof (revolute or prismatic) joint")));
            }
        }
        if p == s {
            return Err(ModelError::Invalid(format!("coupling: joint '{primary}' cannot be coupled to itself")));
        }
        if !(multiplier.is_finite() && multiplier != 0.0 && offset.is_finite()) {
            return Err(ModelError::Invalid(format!("coupling: multiplier must be finite and non-zero and offset finite, got {multiplier}, {offset}")));
        }
        let couplings = &self.declarations.couplings;
        if couplings.iter().any(|c| c.secondary == s || c.secondary == p || c.primary == s) {
            return Err(ModelError::Invalid(format!("coupling: '{secondary}' is coupled already, or '{primary}' is itself a secondary")));
        }
        self.declarations.couplings.push(JointCoupling { primary: p, secondary: s, multiplier, offset });
        Ok(())
    }

    /// Removes every declared coupling (every joint gets its own actuator again).
    pub fn clear_couplings(&mut self) {
        self.declarations.couplings.clear();
    }

    /// The coupling whose secondary is velocity coordinate `k`, if any.
    pub fn coupling_of_secondary(&self, k: usize) -> Option<&JointCoupling> {
        self.declarations.couplings.iter().find(|c| self.joints[c.secondary].idx_v == k)
    }

    /// The velocity coordinates with an actuator, ascending: every coordinate but a free-flyer root's six
    /// and the couplings' secondaries. Actuator `i` drives coordinate `actuated_dofs()[i]`.
    pub fn actuated_dofs(&self) -> Vec<usize> {
        self.joints
            .iter()
            .filter(|j| !matches!(j.kind, JointKind::FreeFlyer | JointKind::Universe))
            .flat_map(|j| j.idx_v..j.idx_v + j.nv())
            .filter(|&k| self.coupling_of_secondary(k).is_none())
            .collect()
    }

    /// Number of actuators.
    pub fn nu(&self) -> usize {
        self.actuated_dofs().len()
    }

    /// Sets every coupled secondary's position (and velocity, when given) from its primary's: the primary
    /// wins, as on the NAO.
    pub fn enforce_couplings(&self, q: &mut [f64], v: Option<&mut [f64]>) {
        for c in &self.declarations.couplings {
            let (p, s) = c.coordinates(self);
            q[s] = c.multiplier * q[p] + c.offset;
        }
        if let Some(v) = v {
            for c in &self.declarations.couplings {
                let (p, s) = c.dofs(self);
                v[s] = c.multiplier * v[p];
            }
        }
    }
}
