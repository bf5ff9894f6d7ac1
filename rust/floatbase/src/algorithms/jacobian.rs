//! Joint and frame Jacobians and the frame acceleration drift `J̇ q̇`.
//!
//! The world joint Jacobian has one column per velocity coordinate: the joint's motion subspace written
//! at the world origin, `⁰Sₖ = ⁰Mᵢ · Sₖ` (for a revolute joint `[p × a; a]`, `a` the world axis through `p`).
//! A frame's Jacobian takes the columns of the joints on its path to the world and rewrites them:
//! world (`⁰S`), local (`ᶠX₀ ⁰S`) or local-world-aligned (linear part at the frame origin, world axes).

use super::kinematics::{forward_kinematics, forward_kinematics_chain, forward_kinematics_vel_chain};
use crate::model::{Data, JointKind, Model};
use crate::spatial::{Motion, Vec3, SE3};

/// In which frame a Jacobian, velocity or acceleration is written (Pinocchio's `ReferenceFrame`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceFrame {
    /// World axes, linear part at the world origin (spatial velocity).
    World,
    /// The frame's own axes and origin (body velocity).
    Local,
    /// World axes, linear part at the frame origin (`[ṗ; ω]`).
    LocalWorldAligned,
}

/// World motion-subspace columns of joint `i` into `data.o_s`, from `data.o_m_i[i]`.
#[inline]
pub(crate) fn update_joint_subspace(model: &Model, data: &mut Data, i: usize) {
    let j = &model.joints[i];
    let m = &data.o_m_i[i];
    match j.kind {
        JointKind::Universe => {}
        JointKind::FreeFlyer => {
            for k in 0..3 {
                let r: Vec3 = m.rot.column(k).into();
                data.o_s[j.idx_v + k] = Motion::new(r, Vec3::zeros());
                data.o_s[j.idx_v + 3 + k] = Motion::new(m.trans.cross(&r), r);
            }
        }
        JointKind::Revolute(a) | JointKind::RevoluteUnbounded(a) => {
            let w = m.rot * a.vector();
            data.o_s[j.idx_v] = Motion::new(m.trans.cross(&w), w);
        }
        JointKind::Prismatic(a) => data.o_s[j.idx_v] = Motion::new(m.rot * a.vector(), Vec3::zeros()),
    }
}

/// Forward kinematics and the world joint Jacobian columns `data.o_s` of every coordinate.
pub fn compute_joint_jacobians(model: &Model, data: &mut Data, q: &[f64]) {
    forward_kinematics(model, data, q);
    for i in 1..model.njoints() {
        update_joint_subspace(model, data, i);
    }
}

/// Writes the Jacobian of a frame with world placement `o_m_f` on joint `joint` into `out` (6 × nv, every
/// column written) from the columns in `data.o_s`.
pub(crate) fn fill_frame_jacobian(model: &Model, data: &Data, joint: usize, o_m_f: &SE3, reference: ReferenceFrame, out: &mut nalgebra::DMatrix<f64>) {
    out.fill(0.0);
    write_path_columns(model, data, joint, o_m_f, reference, out, 0);
}

/// The columns of the frame at `o_m_f` on joint `joint`'s path into rows `row..row + 6` of `out` (the
/// other columns untouched).
fn write_path_columns(model: &Model, data: &Data, joint: usize, o_m_f: &SE3, reference: ReferenceFrame, out: &mut nalgebra::DMatrix<f64>, row: usize) {
    let mut i = joint;
    while i != 0 {
        let j = &model.joints[i];
        for k in j.idx_v..j.idx_v + j.nv() {
            let s = &data.o_s[k];
            let col = match reference {
                ReferenceFrame::World => *s,
                ReferenceFrame::LocalWorldAligned => s.shifted(&o_m_f.trans),
                ReferenceFrame::Local => o_m_f.act_inv_motion(s),
            };
            let c = [col.lin.x, col.lin.y, col.lin.z, col.ang.x, col.ang.y, col.ang.z];
            for (a, x) in c.iter().enumerate() {
                out[(row + a, k)] = *x;
            }
        }
        i = j.parent;
    }
}

/// The Jacobian of frame `frame` at `q` into `data.jacobian` (6 × nv).
pub fn frame_jacobian(model: &Model, data: &mut Data, q: &[f64], frame: usize, reference: ReferenceFrame) {
    let f = &model.frames[frame];
    forward_kinematics_chain(model, data, q, f.parent_joint);
    let mut i = f.parent_joint;
    while i != 0 {
        update_joint_subspace(model, data, i);
        i = model.joints[i].parent;
    }
    let o_m_f = data.o_m_i[f.parent_joint].compose(&f.placement);
    data.o_m_f[frame] = o_m_f;
    let mut jac = std::mem::take(&mut data.jacobian);
    fill_frame_jacobian(model, data, f.parent_joint, &o_m_f, reference, &mut jac);
    data.jacobian = jac;
}

/// The Jacobian of frame `frame` into `out` (6 × nv) from the placements and world columns already in
/// `data` (after [`compute_joint_jacobians`], or any pass that leaves them: `crba`, `com_jacobian`,
/// `compute_all_terms`), as Pinocchio's `getFrameJacobian`.
pub fn get_frame_jacobian(model: &Model, data: &mut Data, frame: usize, reference: ReferenceFrame, out: &mut nalgebra::DMatrix<f64>) {
    let f = &model.frames[frame];
    let o_m_f = data.o_m_i[f.parent_joint].compose(&f.placement);
    data.o_m_f[frame] = o_m_f;
    fill_frame_jacobian(model, data, f.parent_joint, &o_m_f, reference, out);
}

/// The Jacobian columns of frame `frame` on its path into rows `row..row + 6` of `out` (the other
/// columns untouched), from the placements and world columns in `data`; sets `data.o_m_f[frame]`.
pub(crate) fn frame_jacobian_into_rows(model: &Model, data: &mut Data, frame: usize, reference: ReferenceFrame, out: &mut nalgebra::DMatrix<f64>, row: usize) {
    let f = &model.frames[frame];
    let o_m_f = data.o_m_i[f.parent_joint].compose(&f.placement);
    data.o_m_f[frame] = o_m_f;
    write_path_columns(model, data, f.parent_joint, &o_m_f, reference, out, row);
}

/// The drift `J̇ q̇` of frame `frame` from the twists and accelerations a
/// [`forward_kinematics_vel`](super::forward_kinematics_vel) pass at `q̈ = 0` left in `data`.
pub fn get_frame_drift(model: &Model, data: &mut Data, frame: usize, reference: ReferenceFrame) -> Motion {
    frame_drift_from(model, data, frame, reference, false)
}

/// [`get_frame_drift`] from `data.a_drift` (after `compute_all_terms_with_drift`) when `from_drift`.
pub(crate) fn frame_drift_from(model: &Model, data: &mut Data, frame: usize, reference: ReferenceFrame, from_drift: bool) -> Motion {
    let f = &model.frames[frame];
    let i = f.parent_joint;
    let a_f = f.placement.act_inv_motion(if from_drift { &data.a_drift[i] } else { &data.a[i] });
    let o_m_f = data.o_m_i[i].compose(&f.placement);
    data.o_m_f[frame] = o_m_f;
    match reference {
        ReferenceFrame::Local => a_f,
        ReferenceFrame::World => o_m_f.act_motion(&a_f),
        ReferenceFrame::LocalWorldAligned => {
            let v_f = f.placement.act_inv_motion(&data.v[i]);
            let lin = a_f.lin + v_f.ang.cross(&v_f.lin);
            Motion::new(o_m_f.rot * lin, o_m_f.rot * a_f.ang)
        }
    }
}

/// The drift `J̇ q̇` of frame `frame`: its acceleration at `q, v` with `q̈ = 0`, written in `reference`.
/// Local: the spatial acceleration in the frame; world: the same at the world origin; local-world-aligned:
/// the classical acceleration `[p̈; ω̇]` of the frame origin, `p̈ = a + ω × v` (the time derivative of
/// `J_lwa q̇ = [ṗ; ω]`).
pub fn frame_jacobian_drift(model: &Model, data: &mut Data, q: &[f64], v: &[f64], frame: usize, reference: ReferenceFrame) -> Motion {
    forward_kinematics_vel_chain(model, data, q, v, model.frames[frame].parent_joint);
    get_frame_drift(model, data, frame, reference)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::{frame_placement, integrate};
    use crate::testing::{random_state, random_tree, Rng};
    use nalgebra::DVector;

    /// Twist of frame `f` along `q(t) = q ⊕ t v`, by central differences of its placement, in `reference`.
    fn fd_twist(model: &Model, data: &mut Data, q: &[f64], v: &[f64], f: usize, reference: ReferenceFrame) -> Motion {
        let eps = 1e-6;
        let mut qp = vec![0.0; model.nq];
        let mut qm = vec![0.0; model.nq];
        integrate(model, q, v, eps, &mut qp);
        integrate(model, q, v, -eps, &mut qm);
        let mp = frame_placement(model, data, &qp, f);
        let mm = frame_placement(model, data, &qm, f);
        let m0 = frame_placement(model, data, q, f);
        let pdot = (mp.trans - mm.trans) / (2.0 * eps);
        let rdot = (mp.rot - mm.rot) / (2.0 * eps);
        let wx = rdot * m0.rot.transpose(); // [ω]× in world axes
        let w = Vec3::new(wx[(2, 1)] - wx[(1, 2)], wx[(0, 2)] - wx[(2, 0)], wx[(1, 0)] - wx[(0, 1)]) * 0.5;
        let lwa = Motion::new(pdot, w);
        match reference {
            ReferenceFrame::LocalWorldAligned => lwa,
            ReferenceFrame::World => lwa.shifted(&(-m0.trans)),
            ReferenceFrame::Local => Motion::new(m0.rot.transpose() * pdot, m0.rot.transpose() * w),
        }
    }

    const REFS: [ReferenceFrame; 3] = [ReferenceFrame::World, ReferenceFrame::Local, ReferenceFrame::LocalWorldAligned];

    #[test]
    fn frame_jacobians_equal_finite_differences_of_placements() {
        let model = random_tree(41, 14, true);
        let mut data = Data::new(&model);
        let mut rng = Rng::new(9);
        for _ in 0..10 {
            let (q, v) = random_state(&model, &mut rng);
            for f in 1..model.frames.len() {
                for r in REFS {
                    frame_jacobian(&model, &mut data, &q, f, r);
                    let jv = &data.jacobian * DVector::from_column_slice(&v);
                    let fd = fd_twist(&model, &mut data, &q, &v, f, r).to_vec6();
                    let err = (jv - DVector::from_column_slice(fd.as_slice())).amax();
                    assert!(err < 1e-6, "frame {f} {r:?}: {err}");
                }
            }
        }
    }

    #[test]
    fn drift_equals_time_derivative_of_jacobian_times_velocity() {
        // J̇ q̇ = d/dt (J(q(t)) v) along q(t) = q ⊕ t v at fixed v.
        let model = random_tree(42, 12, true);
        let mut data = Data::new(&model);
        let mut rng = Rng::new(10);
        let eps = 1e-6;
        for _ in 0..10 {
            let (q, v) = random_state(&model, &mut rng);
            let vv = DVector::from_column_slice(&v);
            let mut qp = vec![0.0; model.nq];
            let mut qm = vec![0.0; model.nq];
            integrate(&model, &q, &v, eps, &mut qp);
            integrate(&model, &q, &v, -eps, &mut qm);
            for f in [1, model.frames.len() - 1, model.frames.len() / 2] {
                for r in REFS {
                    frame_jacobian(&model, &mut data, &qp, f, r);
                    let jp = &data.jacobian * &vv;
                    frame_jacobian(&model, &mut data, &qm, f, r);
                    let jm = &data.jacobian * &vv;
                    let fd = (jp - jm) / (2.0 * eps);
                    let drift = frame_jacobian_drift(&model, &mut data, &q, &v, f, r).to_vec6();
                    let err = (fd - DVector::from_column_slice(drift.as_slice())).amax();
                    assert!(err < 1e-5, "frame {f} {r:?}: {err}");
                }
            }
        }
    }
}
