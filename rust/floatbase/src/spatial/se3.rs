use super::{skew, Force, Mat3, Mat6, Motion, Vec3};
use std::ops::Mul;

/// A rigid transform: the pose of frame B in frame A, `x_A = rot x_B + trans`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SE3 {
    pub rot: Mat3,
    pub trans: Vec3,
}

impl Default for SE3 {
    fn default() -> Self {
        Self::identity()
    }
}

impl SE3 {
    #[inline]
    pub fn new(rot: Mat3, trans: Vec3) -> Self {
        Self { rot, trans }
    }
    #[inline]
    pub fn identity() -> Self {
        Self { rot: Mat3::identity(), trans: Vec3::zeros() }
    }
    #[inline]
    pub fn from_translation(trans: Vec3) -> Self {
        Self { rot: Mat3::identity(), trans }
    }
    /// URDF `rpy`: `R = Rz(yaw) Ry(pitch) Rx(roll)`.
    pub fn from_rpy_xyz(rpy: [f64; 3], xyz: [f64; 3]) -> Self {
        let rot = *nalgebra::Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).matrix();
        Self { rot, trans: Vec3::new(xyz[0], xyz[1], xyz[2]) }
    }
    #[inline]
    pub fn inverse(&self) -> SE3 {
        let rt = self.rot.transpose();
        SE3 { trans: -(rt * self.trans), rot: rt }
    }
    /// Composition `self ∘ other` (pose of C in A from B in A and C in B).
    #[inline]
    pub fn compose(&self, other: &SE3) -> SE3 {
        SE3 { rot: self.rot * other.rot, trans: self.rot * other.trans + self.trans }
    }
    /// A point of B written in A.
    #[inline]
    pub fn act_point(&self, p: &Vec3) -> Vec3 {
        self.rot * p + self.trans
    }
    /// A point of A written in B.
    #[inline]
    pub fn act_inv_point(&self, p: &Vec3) -> Vec3 {
        self.rot.tr_mul(&(p - self.trans))
    }
    /// A motion written in B, rewritten in A: `ω_A = R ω`, `v_A = R v + p × ω_A`.
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let ang = self.rot * m.ang;
        Motion { lin: self.rot * m.lin + self.trans.cross(&ang), ang }
    }
    /// A motion written in A, rewritten in B: `ω_B = Rᵀ ω`, `v_B = Rᵀ (v − p × ω)`.
    #[inline]
    pub fn act_inv_motion(&self, m: &Motion) -> Motion {
        Motion { lin: self.rot.tr_mul(&(m.lin - self.trans.cross(&m.ang))), ang: self.rot.tr_mul(&m.ang) }
    }
    /// A force written in B, rewritten in A: `f_A = R f`, `n_A = R n + p × f_A`.
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let lin = self.rot * f.lin;
        Force { ang: self.rot * f.ang + self.trans.cross(&lin), lin }
    }
    /// A force written in A, rewritten in B: `f_B = Rᵀ f`, `n_B = Rᵀ (n − p × f)`.
    #[inline]
    pub fn act_inv_force(&self, f: &Force) -> Force {
        Force { lin: self.rot.tr_mul(&f.lin), ang: self.rot.tr_mul(&(f.ang - self.trans.cross(&f.lin))) }
    }
    /// The 6×6 motion transform (adjoint) `[[R, [p]× R], [0, R]]`.
    pub fn action_matrix(&self) -> Mat6 {
        let mut x = Mat6::zeros();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rot);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rot);
        x.fixed_view_mut::<3, 3>(0, 3).copy_from(&(skew(&self.trans) * self.rot));
        x
    }
    /// The 4×4 homogeneous matrix, row-major.
    pub fn to_homogeneous(&self) -> [[f64; 4]; 4] {
        let r = &self.rot;
        let t = &self.trans;
        [
            [r[(0, 0)], r[(0, 1)], r[(0, 2)], t.x],
            [r[(1, 0)], r[(1, 1)], r[(1, 2)], t.y],
            [r[(2, 0)], r[(2, 1)], r[(2, 2)], t.z],
            [0.0, 0.0, 0.0, 1.0],
        ]
    }
}

impl Mul for SE3 {
    type Output = SE3;
    #[inline]
    fn mul(self, o: SE3) -> SE3 {
        self.compose(&o)
    }
}
