use crate::spatial::{Vec3, SE3};

/// A primitive collision shape, in its own frame (capsule and cylinder along local z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    Box { half_extents: Vec3 },
    Sphere { radius: f64 },
    Capsule { radius: f64, half_length: f64 },
    Cylinder { radius: f64, half_length: f64 },
}

/// A collision shape attached to a joint's body.
#[derive(Clone, Debug, PartialEq)]
pub struct Geometry {
    pub name: String,
    pub parent_joint: usize,
    /// Pose of the shape in the parent joint's frame.
    pub placement: SE3,
    pub shape: Shape,
}
