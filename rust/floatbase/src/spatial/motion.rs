use super::{Force, Vec3, Vec6};

/// A spatial motion vector (twist or spatial acceleration) `[v; ω]`, `v` the velocity of the point at the
/// origin of the frame it is expressed in.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Motion {
    pub lin: Vec3,
    pub ang: Vec3,
}

impl Motion {
    #[inline]
    pub fn new(lin: Vec3, ang: Vec3) -> Self {
        Self { lin, ang }
    }
    #[inline]
    pub fn zero() -> Self {
        Self { lin: Vec3::zeros(), ang: Vec3::zeros() }
    }
    #[inline]
    pub fn from_vec6(v: &Vec6) -> Self {
        Self { lin: Vec3::new(v[0], v[1], v[2]), ang: Vec3::new(v[3], v[4], v[5]) }
    }
    #[inline]
    pub fn from_slice(v: &[f64]) -> Self {
        Self { lin: Vec3::new(v[0], v[1], v[2]), ang: Vec3::new(v[3], v[4], v[5]) }
    }
    #[inline]
    pub fn to_vec6(&self) -> Vec6 {
        Vec6::new(self.lin.x, self.lin.y, self.lin.z, self.ang.x, self.ang.y, self.ang.z)
    }
    /// Motion cross product `self × m` (Featherstone's `crm`): `[ω × v_m + v × ω_m; ω × ω_m]`.
    #[inline]
    pub fn cross(&self, m: &Motion) -> Motion {
        Motion { lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang), ang: self.ang.cross(&m.ang) }
    }
    /// Force cross product `self ×* f` (Featherstone's `crf`): `[ω × f; ω × n + v × f]`.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force { lin: self.ang.cross(&f.lin), ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin) }
    }
    /// Power `vᵀ f`.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.lin.dot(&f.lin) + self.ang.dot(&f.ang)
    }
    /// The same motion written at another point: linear part `v + ω × r` at offset `r`.
    #[inline]
    pub fn shifted(&self, r: &Vec3) -> Motion {
        Motion { lin: self.lin + self.ang.cross(r), ang: self.ang }
    }
}

super::impl_six_vector_ops!(Motion);
