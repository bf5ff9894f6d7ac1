//! The constant description of a robot (Pinocchio's `Model`): its kinematic tree, inertias, limits,
//! frames and collision shapes. Algorithms read it and write into a [`Data`].

mod couplings;
mod data;
mod frame;
mod geometry;
mod joint;
pub mod nao;
mod sensors;
pub mod urdf;

pub use couplings::JointCoupling;
pub use data::Data;
pub use frame::{Frame, FrameKind};
pub use geometry::{Geometry, Shape};
pub use joint::{Axis, Joint, JointKind};
pub use sensors::{Declarations, ForcePads, ImuSensor};

use crate::spatial::{Inertia, Vec3, SE3};
use std::fmt;

/// An error in building or querying a model, with what and where.
#[derive(Clone, Debug, PartialEq)]
pub enum ModelError {
    /// A URDF that is not well-formed or not supported; `line` is 1-based where known.
    Urdf { line: Option<u32>, message: String },
    UnknownJoint(String),
    UnknownFrame(String),
    Invalid(String),
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModelError::Urdf { line: Some(l), message } => write!(f, "URDF, line {l}: {message}"),
            ModelError::Urdf { line: None, message } => write!(f, "URDF: {message}"),
            ModelError::UnknownJoint(n) => write!(f, "unknown joint '{n}'"),
            ModelError::UnknownFrame(n) => write!(f, "unknown frame '{n}'"),
            ModelError::Invalid(m) => write!(f, "{m}"),
        }
    }
}

impl std::error::Error for ModelError {}

/// Position, velocity and effort limits of one joint (per coordinate; `inf` when unbounded).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    pub lower: f64,
    pub upper: f64,
    pub velocity: f64,
    pub effort: f64,
}

impl Default for JointLimits {
    fn default() -> Self {
        Self { lower: f64::NEG_INFINITY, upper: f64::INFINITY, velocity: f64::INFINITY, effort: f64::INFINITY }
    }
}

/// A kinematic tree in depth-first order: joint 0 is the world, every joint's parent comes before it and
/// every subtree is the contiguous range `i..subtree_end[i]`.
#[derive(Clone, Debug)]
pub struct Model {
    pub name: String,
    pub joints: Vec<Joint>,
    /// Inertia of the body moved by each joint, in that joint's frame.
    pub inertias: Vec<Inertia>,
    /// One past the last joint of each joint's subtree.
    pub subtree_end: Vec<usize>,
    pub frames: Vec<Frame>,
    pub geometries: Vec<Geometry>,
    pub nq: usize,
    pub nv: usize,
    /// Lower and upper position limits per configuration coordinate (`nq`).
    pub lower_limit: Vec<f64>,
    pub upper_limit: Vec<f64>,
    /// Velocity and effort limits per velocity coordinate (`nv`).
    pub velocity_limit: Vec<f64>,
    pub effort_limit: Vec<f64>,
    /// The joint owning each velocity coordinate.
    pub dof_joint: Vec<usize>,
    /// The parent of each velocity coordinate in the tree of coordinates (`λ(k)` of Featherstone's sparse
    /// factorization): the previous coordinate of the same joint, else the last of the parent joint.
    pub dof_parent: Vec<Option<usize>>,
    /// The strict ancestors of each coordinate, nearest first (`λ(k), λ(λ(k)), …`).
    pub dof_ancestors: Vec<Vec<usize>>,
    pub gravity: Vec3,
    /// Sensors and the standing configuration the model declares (none for a bare URDF).
    pub declarations: Declarations,
}

impl Model {
    /// An empty model: the world joint alone.
    pub fn new(name: &str) -> Model {
        let universe = Joint {
            name: "universe".into(),
            kind: JointKind::Universe,
            parent: 0,
            placement: SE3::identity(),
            idx_q: 0,
            idx_v: 0,
        };
        let frame = Frame { name: "universe".into(), kind: FrameKind::Joint, parent_joint: 0, placement: SE3::identity() };
        Model {
            name: name.into(),
            joints: vec![universe],
            inertias: vec![Inertia::zero()],
            subtree_end: vec![1],
            frames: vec![frame],
            geometries: Vec::new(),
            nq: 0,
            nv: 0,
            lower_limit: Vec::new(),
            upper_limit: Vec::new(),
            velocity_limit: Vec::new(),
            effort_limit: Vec::new(),
            dof_joint: Vec::new(),
            dof_parent: Vec::new(),
            dof_ancestors: Vec::new(),
            gravity: Vec3::new(0.0, 0.0, -9.81),
            declarations: Declarations::default(),
        }
    }

    /// Number of joints including the world joint 0.
    #[inline]
    pub fn njoints(&self) -> usize {
        self.joints.len()
    }

    /// Whether joint 1 is a free flyer (a floating base).
    pub fn has_floating_base(&self) -> bool {
        self.joints.get(1).is_some_and(|j| j.kind == JointKind::FreeFlyer)
    }

    /// Adds a joint under `parent` (which must be the last joint added or one of its ancestors, keeping
    /// the depth-first order) with its frame; returns the new joint's index.
    pub fn add_joint(&mut self, parent: usize, kind: JointKind, name: &str, placement: SE3, limits: JointLimits) -> Result<usize, ModelError> {
        let id = self.joints.len();
        if parent >= id {
            return Err(ModelError::Invalid(format!("joint '{name}': parent {parent} does not exist")));
        }
        if self.subtree_end[parent] != id {
            return Err(ModelError::Invalid(format!("joint '{name}': joints must be added in depth-first order")));
        }
        if kind == JointKind::Universe {
            return Err(ModelError::Invalid(format!("joint '{name}': only joint 0 is the universe")));
        }
        if kind == JointKind::FreeFlyer && parent != 0 {
            return Err(ModelError::Invalid(format!("joint '{name}': a free flyer must be a root joint")));
        }
        if self.joints.iter().any(|j| j.name == name) {
            return Err(ModelError::Invalid(format!("joint '{name}' is defined twice")));
        }
        let joint = Joint { name: name.into(), kind, parent, placement, idx_q: self.nq, idx_v: self.nv };
        match kind {
            JointKind::FreeFlyer => {
                // Pinocchio's bounds: the position is free, the quaternion in [-1, 1].
                for k in 0..7 {
                    let b = if k < 3 { f64::INFINITY } else { 1.0 };
                    self.lower_limit.push(-b);
                    self.upper_limit.push(b);
                }
                for _ in 0..6 {
                    self.velocity_limit.push(f64::INFINITY);
                    self.effort_limit.push(f64::INFINITY);
                }
            }
            JointKind::RevoluteUnbounded(_) => {
                for _ in 0..2 {
                    self.lower_limit.push(-1.01);
                    self.upper_limit.push(1.01);
                }
                self.velocity_limit.push(limits.velocity);
                self.effort_limit.push(limits.effort);
            }
            _ => {
                self.lower_limit.push(limits.lower);
                self.upper_limit.push(limits.upper);
                self.velocity_limit.push(limits.velocity);
                self.effort_limit.push(limits.effort);
            }
        }
        let parent_last = if parent == 0 { None } else { Some(self.joints[parent].idx_v + self.joints[parent].nv() - 1) };
        for k in 0..kind.nv() {
            self.dof_joint.push(id);
            let p = if k == 0 { parent_last } else { Some(self.nv + k - 1) };
            self.dof_parent.push(p);
            let ancestors = match p {
                Some(p) => std::iter::once(p).chain(self.dof_ancestors[p].iter().copied()).collect(),
                None => Vec::new(),
            };
            self.dof_ancestors.push(ancestors);
        }
        self.nq += kind.nq();
        self.nv += kind.nv();
        self.joints.push(joint);
        self.inertias.push(Inertia::zero());
        self.subtree_end.push(id + 1);
        let mut a = parent;
        loop {
            self.subtree_end[a] = id + 1;
            if a == 0 {
                break;
            }
            a = self.joints[a].parent;
        }
        self.frames.push(Frame { name: name.into(), kind: FrameKind::Joint, parent_joint: id, placement: SE3::identity() });
        Ok(id)
    }

    /// Rigidly attaches a body of inertia `inertia` (given in its own frame, placed at `placement` in the
    /// joint frame) to joint `joint`.
    pub fn append_body(&mut self, joint: usize, inertia: &Inertia, placement: &SE3) {
        self.inertias[joint] += inertia.transformed(placement);
    }

    pub fn add_frame(&mut self, frame: Frame) -> usize {
        self.frames.push(frame);
        self.frames.len() - 1
    }

    pub fn add_geometry(&mut self, geometry: Geometry) -> usize {
        self.geometries.push(geometry);
        self.geometries.len() - 1
    }

    /// Index of a joint by name.
    pub fn joint_id(&self, name: &str) -> Result<usize, ModelError> {
        self.joints.iter().position(|j| j.name == name).ok_or_else(|| ModelError::UnknownJoint(name.into()))
    }

    /// Index of a frame by name (the first, as in Pinocchio, when a link and a joint share a name).
    pub fn frame_id(&self, name: &str) -> Result<usize, ModelError> {
        self.frames.iter().position(|f| f.name == name).ok_or_else(|| ModelError::UnknownFrame(name.into()))
    }

    /// Total mass of the robot.
    pub fn total_mass(&self) -> f64 {
        self.inertias.iter().map(|i| i.mass).sum()
    }

    /// Whether joint `ancestor` is `joint` or on its path to the world.
    #[inline]
    pub fn supports(&self, ancestor: usize, joint: usize) -> bool {
        ancestor <= joint && joint < self.subtree_end[ancestor]
    }

    /// The neutral configuration: base at the origin with the identity orientation, joints at zero.
    pub fn neutral(&self) -> Vec<f64> {
        let mut q = vec![0.0; self.nq];
        for j in &self.joints {
            match j.kind {
                JointKind::FreeFlyer => q[j.idx_q + 6] = 1.0,
                JointKind::RevoluteUnbounded(_) => q[j.idx_q] = 1.0,
                _ => {}
            }
        }
        q
    }

    /// Names of the joints with degrees of freedom, in `q` order.
    pub fn joint_names(&self) -> Vec<String> {
        self.joints.iter().skip(1).map(|j| j.name.clone()).collect()
    }

    pub fn frame_names(&self) -> Vec<String> {
        self.frames.iter().map(|f| f.name.clone()).collect()
    }
}
