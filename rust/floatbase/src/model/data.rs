use super::Model;
use crate::spatial::{Force, Inertia, Mat3, Mat6, Motion, Vec3, Vec6, SE3};
use nalgebra::DMatrix;

/// Scratch space and results of the algorithms for one [`Model`] (Pinocchio's `Data`). Allocated once;
/// the algorithms only write into it.
#[derive(Clone, Debug)]
pub struct Data {
    /// Pose of each joint frame in its parent joint frame, `λ(i)Mᵢ(q)`.
    pub li_m_i: Vec<SE3>,
    /// Pose of each joint frame in the world, `⁰Mᵢ(q)`.
    pub o_m_i: Vec<SE3>,
    /// Pose of each frame in the world.
    pub o_m_f: Vec<SE3>,
    /// Body twist and spatial acceleration of each joint frame, in that frame.
    pub v: Vec<Motion>,
    pub a: Vec<Motion>,
    /// Net spatial force on each body (RNEA), in its joint frame.
    pub f: Vec<Force>,
    /// Twist and spatial acceleration of each body in the world frame.
    pub ov: Vec<Motion>,
    /// Spatial accelerations at `q̈ = 0` without gravity (local frames), for contact drifts: filled by
    /// `compute_all_terms_with_drift` beside `a` (which holds them with gravity).
    pub a_drift: Vec<Motion>,
    pub oa: Vec<Motion>,
    /// Body inertias and composite (subtree) inertias in the world frame.
    pub o_y: Vec<Inertia>,
    pub o_ycrb: Vec<Inertia>,
    /// Motion subspace column of each velocity coordinate, in the world frame (the world joint Jacobian).
    pub o_s: Vec<Motion>,
    /// Joint torques (RNEA), joint accelerations (ABA): `nv`.
    pub tau: Vec<f64>,
    pub ddq: Vec<f64>,
    /// Joint-space inertia matrix (CRBA), `nv × nv`, both triangles filled.
    pub mass_matrix: DMatrix<f64>,
    /// The sparse `M = Lᵀ D L` factor of `mass_matrix` (cholesky): `L` below the diagonal, `D` on it.
    pub mass_factor: DMatrix<f64>,
    /// A frame Jacobian, `6 × nv`.
    pub jacobian: DMatrix<f64>,
    /// Centre of mass and its Jacobian (`3 × nv`).
    pub com: Vec3,
    pub com_jacobian: DMatrix<f64>,
    // ABA scratch: articulated inertias and bias forces (world frame), and per-coordinate `U`, `D⁻¹`, `u`.
    pub(crate) yaba: Vec<Mat6>,
    pub(crate) pa: Vec<Vec6>,
    pub(crate) c: Vec<Motion>,
    pub(crate) u_col: Vec<Vec6>,
    pub(crate) d_inv: Vec<f64>,
    pub(crate) u: Vec<f64>,
    /// Each body's inertia with its rotational inertia about the centre of mass (`rot_com`), the
    /// constant part of transforming it into the world; recomputed when the model's inertia differs.
    pub(crate) rot_com: Vec<(Inertia, Mat3)>,
}

impl Data {
    /// `model.inertias[i]` in the world frame at pose `pose`, as `Inertia::transformed` (bit for bit),
    /// its rotational inertia about the COM cached.
    #[inline]
    pub(crate) fn world_inertia(rot_com: &mut [(Inertia, Mat3)], model: &Model, i: usize, pose: &SE3) -> Inertia {
        let y = &model.inertias[i];
        let (cached, rc) = &mut rot_com[i];
        let same = cached.mass.to_bits() == y.mass.to_bits()
            && cached.h.iter().zip(y.h.iter()).all(|(a, b)| a.to_bits() == b.to_bits())
            && cached.rot_o.iter().zip(y.rot_o.iter()).all(|(a, b)| a.to_bits() == b.to_bits());
        if !same {
            *cached = *y;
            *rc = y.rot_com();
        }
        y.transformed_with_rot_com(rc, pose)
    }
}

impl Data {
    pub fn new(model: &Model) -> Data {
        let nj = model.njoints();
        let nv = model.nv;
        Data {
            li_m_i: vec![SE3::identity(); nj],
            o_m_i: vec![SE3::identity(); nj],
            o_m_f: vec![SE3::identity(); model.frames.len()],
            v: vec![Motion::zero(); nj],
            a: vec![Motion::zero(); nj],
            f: vec![Force::zero(); nj],
            ov: vec![Motion::zero(); nj],
            a_drift: vec![Motion::zero(); nj],
            oa: vec![Motion::zero(); nj],
            o_y: vec![Inertia::zero(); nj],
            o_ycrb: vec![Inertia::zero(); nj],
            o_s: vec![Motion::zero(); nv],
            tau: vec![0.0; nv],
            ddq: vec![0.0; nv],
            mass_matrix: DMatrix::zeros(nv, nv),
            mass_factor: DMatrix::zeros(nv, nv),
            jacobian: DMatrix::zeros(6, nv),
            com: Vec3::zeros(),
            com_jacobian: DMatrix::zeros(3, nv),
            yaba: vec![Mat6::zeros(); nj],
            pa: vec![Vec6::zeros(); nj],
            c: vec![Motion::zero(); nj],
            u_col: vec![Vec6::zeros(); nv],
            d_inv: vec![0.0; nv],
            u: vec![0.0; nv],
            rot_com: model.inertias.iter().map(|y| (*y, y.rot_com())).collect(),
        }
    }
}
