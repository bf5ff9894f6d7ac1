use crate::spatial::{Mat3, Motion, Vec3, SE3};

/// A joint axis, with the coordinate axes kept apart so the kernels can take the cheap path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Axis {
    X,
    Y,
    Z,
    /// Any other unit vector.
    Unit(Vec3),
}

impl Axis {
    /// Classifies a (not necessarily unit) direction; `None` for a zero vector.
    pub fn from_direction(d: Vec3) -> Option<Axis> {
        let n = d.norm();
        if !(n > 1e-12) || !n.is_finite() {
            return None;
        }
        let u = d / n;
        let axis = if u == Vec3::x() {
            Axis::X
        } else if u == Vec3::y() {
            Axis::Y
        } else if u == Vec3::z() {
            Axis::Z
        } else {
            Axis::Unit(u)
        };
        Some(axis)
    }
    #[inline]
    pub fn vector(&self) -> Vec3 {
        match self {
            Axis::X => Vec3::x(),
            Axis::Y => Vec3::y(),
            Axis::Z => Vec3::z(),
            Axis::Unit(u) => *u,
        }
    }
    /// Rotation by angle `θ` (given as `cos θ`, `sin θ`) about the axis (Rodrigues).
    #[inline]
    pub fn rotation(&self, c: f64, s: f64) -> Mat3 {
        match self {
            Axis::X => Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
            Axis::Y => Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
            Axis::Z => Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
            Axis::Unit(u) => {
                let t = 1.0 - c;
                let (x, y, z) = (u.x, u.y, u.z);
                Mat3::new(
                    t * x * x + c,
                    t * x * y - s * z,
                    t * x * z + s * y,
                    t * x * y + s * z,
                    t * y * y + c,
                    t * y * z - s * x,
                    t * x * z - s * y,
                    t * y * z + s * x,
                    t * z * z + c,
                )
            }
        }
    }
}

/// The joint models floatbase knows, with Pinocchio's configuration conventions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointKind {
    /// The world ("universe", joint 0); no degrees of freedom.
    Universe,
    /// 6-DoF root: `q = [x y z qx qy qz qw]` (pose in the parent), `v = [v; ω]` in the joint's own frame.
    FreeFlyer,
    /// URDF `revolute`: `q = θ`.
    Revolute(Axis),
    /// URDF `continuous`: `q = [cos θ, sin θ]`, `v = θ̇` (Pinocchio's unbounded revolute).
    RevoluteUnbounded(Axis),
    /// URDF `prismatic`: `q = d`.
    Prismatic(Axis),
}

impl JointKind {
    #[inline]
    pub fn nq(&self) -> usize {
        match self {
            JointKind::Universe => 0,
            JointKind::FreeFlyer => 7,
            JointKind::Revolute(_) | JointKind::Prismatic(_) => 1,
            JointKind::RevoluteUnbounded(_) => 2,
        }
    }
    #[inline]
    pub fn nv(&self) -> usize {
        match self {
            JointKind::Universe => 0,
            JointKind::FreeFlyer => 6,
            _ => 1,
        }
    }
    /// Short name as Pinocchio prints it, for reports.
    pub fn short_name(&self) -> &'static str {
        match self {
            JointKind::Universe => "universe",
            JointKind::FreeFlyer => "free_flyer",
            JointKind::Revolute(_) => "revolute",
            JointKind::RevoluteUnbounded(_) => "continuous",
            JointKind::Prismatic(_) => "prismatic",
        }
    }
    /// The joint transform `M_J(q)` (successor frame in the joint's placement frame).
    #[inline]
    pub fn transform(&self, q: &[f64]) -> SE3 {
        match self {
            JointKind::Universe => SE3::identity(),
            JointKind::FreeFlyer => {
                let quat = nalgebra::UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(q[6], q[3], q[4], q[5]));
                SE3::new(*quat.to_rotation_matrix().matrix(), Vec3::new(q[0], q[1], q[2]))
            }
            JointKind::Revolute(a) => {
                let (s, c) = q[0].sin_cos();
                SE3::new(a.rotation(c, s), Vec3::zeros())
            }
            JointKind::RevoluteUnbounded(a) => SE3::new(a.rotation(q[0], q[1]), Vec3::zeros()),
            JointKind::Prismatic(a) => SE3::new(Mat3::identity(), a.vector() * q[0]),
        }
    }
    /// The motion subspace column of a 1-DoF joint, in the joint frame.
    #[inline]
    pub fn axis_motion(&self) -> Motion {
        match self {
            JointKind::Revolute(a) | JointKind::RevoluteUnbounded(a) => Motion::new(Vec3::zeros(), a.vector()),
            JointKind::Prismatic(a) => Motion::new(a.vector(), Vec3::zeros()),
            _ => Motion::zero(),
        }
    }
}

/// A joint of the kinematic tree and where its coordinates live in `q` and `v`.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    pub parent: usize,
    /// Pose of the joint frame in the parent joint's frame at `q = neutral`.
    pub placement: SE3,
    pub idx_q: usize,
    pub idx_v: usize,
}

impl Joint {
    #[inline]
    pub fn nq(&self) -> usize {
        self.kind.nq()
    }
    #[inline]
    pub fn nv(&self) -> usize {
        self.kind.nv()
    }
}

impl JointKind {
    /// `placement · M_J(q)` without forming `M_J`: a rotation about a coordinate axis only mixes two columns.
    #[inline]
    pub fn local_placement(&self, placement: &SE3, q: &[f64]) -> SE3 {
        let p = &placement.rot;
        match self {
            JointKind::Revolute(axis) | JointKind::RevoluteUnbounded(axis) => {
                let (c, s) = match self {
                    JointKind::Revolute(_) => {
                        let (s, c) = q[0].sin_cos();
                        (c, s)
                    }
                    _ => (q[0], q[1]),
                };
                let rot = match axis {
                    Axis::X => Mat3::from_columns(&[p.column(0).into(), p.column(1) * c + p.column(2) * s, p.column(2) * c - p.column(1) * s]),
                    Axis::Y => Mat3::from_columns(&[p.column(0) * c - p.column(2) * s, p.column(1).into(), p.column(0) * s + p.column(2) * c]),
                    Axis::Z => Mat3::from_columns(&[p.column(0) * c + p.column(1) * s, p.column(1) * c - p.column(0) * s, p.column(2).into()]),
                    Axis::Unit(_) => p * axis.rotation(c, s),
                };
                SE3::new(rot, placement.trans)
            }
            JointKind::Prismatic(axis) => SE3::new(*p, placement.trans + p * (axis.vector() * q[0])),
            JointKind::Universe => *placement,
            JointKind::FreeFlyer => placement.compose(&self.transform(q)),
        }
    }
}
