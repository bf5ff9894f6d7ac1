use super::{Vec3, Vec6};
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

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

impl Add for Force {
    type Output = Force;
    #[inline]
    fn add(self, o: Force) -> Force {
        Force { lin: self.lin + o.lin, ang: self.ang + o.ang }
    }
}
impl Sub for Force {
    type Output = Force;
    #[inline]
    fn sub(self, o: Force) -> Force {
        Force { lin: self.lin - o.lin, ang: self.ang - o.ang }
    }
}
impl AddAssign for Force {
    #[inline]
    fn add_assign(&mut self, o: Force) {
        self.lin += o.lin;
        self.ang += o.ang;
    }
}
impl SubAssign for Force {
    #[inline]
    fn sub_assign(&mut self, o: Force) {
        self.lin -= o.lin;
        self.ang -= o.ang;
    }
}
impl Neg for Force {
    type Output = Force;
    #[inline]
    fn neg(self) -> Force {
        Force { lin: -self.lin, ang: -self.ang }
    }
}
impl Mul<f64> for Force {
    type Output = Force;
    #[inline]
    fn mul(self, s: f64) -> Force {
        Force { lin: self.lin * s, ang: self.ang * s }
    }
}
