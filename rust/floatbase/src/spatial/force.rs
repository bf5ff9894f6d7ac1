use super::{Vec3, Vec6};

/// A spatial force (wrench) `[f; n]`, `n` the moment about the origin of the frame it is expressed in.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Force {
    pub lin: Vec3,
    pub ang: Vec3,
}

impl Force {
    #[inline]
    pub fn new(lin: Vec3, ang: Vec3) -> Self {
        Self { lin, ang }
    }
    #[inline]
    pub fn zero() -> Self {
        Self { lin: Vec3::zeros(), ang: Vec3::zeros() }
    }
    #[inline]
    pub fn to_vec6(&self) -> Vec6 {
        Vec6::new(self.lin.x, self.lin.y, self.lin.z, self.ang.x, self.ang.y, self.ang.z)
    }
    #[inline]
    pub fn from_vec6(v: &Vec6) -> Self {
        Self { lin: Vec3::new(v[0], v[1], v[2]), ang: Vec3::new(v[3], v[4], v[5]) }
    }
    /// A pure force `f` acting at point `p`: moment `p × f` about the origin.
    #[inline]
    pub fn at_point(f: Vec3, p: &Vec3) -> Self {
        Self { ang: p.cross(&f), lin: f }
    }
}

super::impl_six_vector_ops!(Force);
