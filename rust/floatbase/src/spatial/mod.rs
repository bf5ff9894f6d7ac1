//! Spatial (6-D) algebra of rigid bodies, after Featherstone, "Rigid Body Dynamics Algorithms" (2008), ch. 2.
//!
//! nalgebra gives the 3-D pieces; it has no spatial motion/force/inertia types, so these few are ours.
//! Conventions are Pinocchio's: 6-D vectors are ordered `[linear; angular]`, a motion is expressed at the
//! origin of the frame it is written in, and `SE3 { rot, trans }` is the pose of a frame in its parent.

/// The vector-space operators of a 6-D type with `lin` and `ang` parts (motions and forces alike).
macro_rules! impl_six_vector_ops {
    ($t:ty) => {
        impl std::ops::Add for $t {
            type Output = $t;
            #[inline]
            fn add(self, o: $t) -> $t {
                Self { lin: self.lin + o.lin, ang: self.ang + o.ang }
            }
        }
        impl std::ops::Sub for $t {
            type Output = $t;
            #[inline]
            fn sub(self, o: $t) -> $t {
                Self { lin: self.lin - o.lin, ang: self.ang - o.ang }
            }
        }
        impl std::ops::AddAssign for $t {
            #[inline]
            fn add_assign(&mut self, o: $t) {
                self.lin += o.lin;
                self.ang += o.ang;
            }
        }
        impl std::ops::SubAssign for $t {
            #[inline]
            fn sub_assign(&mut self, o: $t) {
                self.lin -= o.lin;
                self.ang -= o.ang;
            }
        }
        impl std::ops::Neg for $t {
            type Output = $t;
            #[inline]
            fn neg(self) -> $t {
                Self { lin: -self.lin, ang: -self.ang }
            }
        }
        impl std::ops::Mul<f64> for $t {
            type Output = $t;
            #[inline]
            fn mul(self, s: f64) -> $t {
                Self { lin: self.lin * s, ang: self.ang * s }
            }
        }
    };
}
pub(crate) use impl_six_vector_ops;

mod force;
pub mod polygon;
mod inertia;
mod motion;
mod se3;

pub use force::Force;
pub use inertia::Inertia;
pub use motion::Motion;
pub use se3::SE3;

pub type Vec3 = nalgebra::Vector3<f64>;
pub type Mat3 = nalgebra::Matrix3<f64>;
pub type Vec6 = nalgebra::Vector6<f64>;
pub type Mat6 = nalgebra::Matrix6<f64>;

/// The tilt (rad) of a frame (a sole, the trunk) with rotation `rot` from level: the angle between its z axis and the world's.
#[inline]
pub fn tilt(rot: &Mat3) -> f64 {
    rot[(2, 2)].clamp(-1.0, 1.0).acos()
}

/// The skew-symmetric matrix `[a]×` with `[a]× b = a × b`.
#[inline]
pub fn skew(a: &Vec3) -> Mat3 {
    Mat3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// `-[a]×[a]× = |a|² I − a aᵀ`, the inertia of a unit point mass at `a` about the origin.
#[inline]
pub fn skew_square_neg(a: &Vec3) -> Mat3 {
    let (x, y, z) = (a.x, a.y, a.z);
    Mat3::new(y * y + z * z, -x * y, -x * z, -x * y, x * x + z * z, -y * z, -x * z, -y * z, x * x + y * y)
}
