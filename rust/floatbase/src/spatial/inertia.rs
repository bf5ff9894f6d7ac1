use super::{skew, skew_square_neg, Force, Mat3, Mat6, Motion, Vec3, SE3};

/// A spatial inertia in the 10-parameter form `(m, h = m c, I_O)`, with `I_O` the rotational inertia about
/// the origin of its frame. In this form a sum of bodies is a sum of parameters and the frame change is cheap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    pub mass: f64,
    /// First moment of mass `m c`.
    pub h: Vec3,
    /// Rotational inertia about the frame origin, `I_c − m [c]×²`.
    pub rot_o: Mat3,
}

impl Default for Inertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl Inertia {
    pub fn zero() -> Self {
        Self { mass: 0.0, h: Vec3::zeros(), rot_o: Mat3::zeros() }
    }
    /// From mass, centre of mass `c` and rotational inertia `I_c` about the centre of mass (frame axes).
    pub fn from_com(mass: f64, com: Vec3, rot_com: Mat3) -> Self {
        Self { mass, h: com * mass, rot_o: rot_com + skew_square_neg(&com) * mass }
    }
    #[inline]
    pub fn com(&self) -> Vec3 {
        if self.mass > 0.0 {
            self.h / self.mass
        } else {
            Vec3::zeros()
        }
    }
    /// Rotational inertia about the centre of mass.
    pub fn rot_com(&self) -> Mat3 {
        if self.mass > 0.0 {
            self.rot_o - skew_square_neg(&self.h) / self.mass
        } else {
            self.rot_o
        }
    }
    /// Momentum `I v`: `[m v − h × ω; I_O ω + h × v]`.
    #[inline]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        Force { lin: v.lin * self.mass - self.h.cross(&v.ang), ang: self.rot_o * v.ang + self.h.cross(&v.lin) }
    }
    /// The inertia of a body written in B, rewritten in A (`pose` is B in A).
    #[inline]
    pub fn transformed(&self, pose: &SE3) -> Inertia {
        self.transformed_with_rot_com(&self.rot_com(), pose)
    }
    /// [`Inertia::transformed`] given `rot_c = self.rot_com()` (computed once for a body that is
    /// transformed often; the same result bit for bit).
    #[inline]
    pub fn transformed_with_rot_com(&self, rot_c: &Mat3, pose: &SE3) -> Inertia {
        let r = &pose.rot;
        let p = &pose.trans;
        // I_c is frame independent up to rotation: I_O,A = R I_c Rᵀ − m [c_A]×², c_A = R c + p.
        let h_rot = r * self.h;
        let h = h_rot + p * self.mass;
        let rot_o = r * *rot_c * r.transpose() + if self.mass > 0.0 { skew_square_neg(&h) / self.mass } else { Mat3::zeros() };
        Inertia { mass: self.mass, h, rot_o }
    }
    /// The 6×6 matrix `[[m I, −[h]×], [[h]×, I_O]]`.
    pub fn matrix(&self) -> Mat6 {
        let mut m = Mat6::zeros();
        let hx = skew(&self.h);
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&(Mat3::identity() * self.mass));
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-hx));
        m.fixed_view_mut::<3, 3>(3, 0).copy_from(&hx);
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rot_o);
        m
    }
    /// Kinetic energy `½ vᵀ I v`.
    pub fn kinetic_energy(&self, v: &Motion) -> f64 {
        0.5 * v.dot(&self.mul_motion(v))
    }
}

impl std::ops::Add for Inertia {
    type Output = Inertia;
    #[inline]
    fn add(self, o: Inertia) -> Inertia {
        Inertia { mass: self.mass + o.mass, h: self.h + o.h, rot_o: self.rot_o + o.rot_o }
    }
}
impl std::ops::AddAssign for Inertia {
    #[inline]
    fn add_assign(&mut self, o: Inertia) {
        self.mass += o.mass;
        self.h += o.h;
        self.rot_o += o.rot_o;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose() -> SE3 {
        SE3::from_rpy_xyz([0.3, -0.7, 1.1], [0.2, -0.5, 0.9])
    }

    #[test]
    fn transformed_inertia_matches_matrix_congruence() {
        let i = Inertia::from_com(1.3, Vec3::new(0.1, -0.2, 0.05), Mat3::new(0.02, 0.001, 0.0, 0.001, 0.03, 0.002, 0.0, 0.002, 0.025));
        let x = pose();
        // I_A = X* I_B X⁻¹ with X* the force transform; X⁻ᵀ = X* for spatial transforms.
        let xinv = x.inverse().action_matrix();
        let expected = xinv.transpose() * i.matrix() * xinv;
        assert!((i.transformed(&x).matrix() - expected).norm() < 1e-12);
    }

    #[test]
    fn motion_and_force_transforms_are_dual() {
        let x = pose();
        let m = Motion::new(Vec3::new(0.3, 0.1, -0.4), Vec3::new(1.0, -2.0, 0.5));
        let f = Force::new(Vec3::new(-1.0, 0.4, 2.0), Vec3::new(0.2, 0.3, -0.1));
        // Power is frame independent.
        assert!((x.act_motion(&m).dot(&x.act_force(&f)) - m.dot(&f)).abs() < 1e-12);
        let back = x.act_inv_motion(&x.act_motion(&m));
        assert!((back.to_vec6() - m.to_vec6()).norm() < 1e-12);
        assert!((x.action_matrix() * m.to_vec6() - x.act_motion(&m).to_vec6()).norm() < 1e-12);
        let fb = x.act_inv_force(&x.act_force(&f));
        assert!((fb.to_vec6() - f.to_vec6()).norm() < 1e-12);
    }
}
