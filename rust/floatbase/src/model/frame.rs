use crate::spatial::SE3;

/// What a frame marks, as in Pinocchio.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameKind {
    /// The frame of a joint.
    Joint,
    /// A link of the URDF (possibly merged into its parent body through fixed joints).
    Body,
    /// A fixed joint of the URDF, kept as a frame after merging.
    FixedJoint,
    /// A frame the user adds (sole, sensor site, ...).
    Operational,
}

/// A named frame rigidly attached to a joint.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    pub name: String,
    pub kind: FrameKind,
    /// The joint whose body carries this frame.
    pub parent_joint: usize,
    /// Pose of the frame in the parent joint's frame.
    pub placement: SE3,
}
