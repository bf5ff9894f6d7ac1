//! Forward kinematics: `λ(i)Mᵢ = λ(i)Xᵢ,placement · M_J(qᵢ)`, `⁰Mᵢ = ⁰M_λ(i) · λ(i)Mᵢ`.

use crate::model::{Data, JointKind, Model};
use crate::spatial::Motion;

/// Placements of every joint in its parent (`data.li_m_i`) and in the world (`data.o_m_i`).
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) {
    debug_assert_eq!(q.len(), model.nq);
    for i in 1..model.njoints() {
        let j = &model.joints[i];
        let li = j.kind.local_placement(&j.placement, &q[j.idx_q..]);
        data.li_m_i[i] = li;
        data.o_m_i[i] = if j.parent == 0 { li } else { data.o_m_i[j.parent].compose(&li) };
    }
}

/// The joint velocity `S vᵢ` of joint `i`, in its frame.
#[inline]
pub(crate) fn joint_motion(kind: &JointKind, v: &[f64]) -> Motion {
    match kind {
        JointKind::FreeFlyer => Motion::from_slice(v),
        JointKind::Universe => Motion::zero(),
        _ => kind.axis_motion() * v[0],
    }
}

/// Placements, body twists `data.v` and spatial accelerations `data.a` (local frames, no gravity):
/// `vᵢ = ⁱX_λ v_λ + S q̇ᵢ`, `aᵢ = ⁱX_λ a_λ + S q̈ᵢ + vᵢ × S q̇ᵢ`.
pub fn forward_kinematics_vel(model: &Model, data: &mut Data, q: &[f64], v: &[f64], a: &[f64]) {
    data.v[0] = Motion::zero();
    data.a[0] = Motion::zero();
    for i in 1..model.njoints() {
        let j = &model.joints[i];
        let li = j.kind.local_placement(&j.placement, &q[j.idx_q..]);
        data.li_m_i[i] = li;
        data.o_m_i[i] = if j.parent == 0 { li } else { data.o_m_i[j.parent].compose(&li) };
        let vj = joint_motion(&j.kind, &v[j.idx_v..]);
        let aj = joint_motion(&j.kind, &a[j.idx_v..]);
        let vi = li.act_inv_motion(&data.v[j.parent]) + vj;
        data.a[i] = li.act_inv_motion(&data.a[j.parent]) + aj + vi.cross(&vj);
        data.v[i] = vi;
    }
}

/// Placements of joint `joint` and its ancestors only (a frame's Jacobian or placement needs no more).
pub fn forward_kinematics_chain(model: &Model, data: &mut Data, q: &[f64], joint: usize) {
    if joint == 0 {
        return;
    }
    let j = &model.joints[joint];
    forward_kinematics_chain(model, data, q, j.parent);
    let li = j.kind.local_placement(&j.placement, &q[j.idx_q..]);
    data.li_m_i[joint] = li;
    data.o_m_i[joint] = if j.parent == 0 { li } else { data.o_m_i[j.parent].compose(&li) };
}

/// [`forward_kinematics_vel`] for joint `joint` and its ancestors only, with `q̈ = 0`.
pub fn forward_kinematics_vel_chain(model: &Model, data: &mut Data, q: &[f64], v: &[f64], joint: usize) {
    if joint == 0 {
        data.v[0] = Motion::zero();
        data.a[0] = Motion::zero();
        return;
    }
    let j = &model.joints[joint];
    forward_kinematics_vel_chain(model, data, q, v, j.parent);
    let li = j.kind.local_placement(&j.placement, &q[j.idx_q..]);
    data.li_m_i[joint] = li;
    data.o_m_i[joint] = if j.parent == 0 { li } else { data.o_m_i[j.parent].compose(&li) };
    let vj = joint_motion(&j.kind, &v[j.idx_v..]);
    let vi = li.act_inv_motion(&data.v[j.parent]) + vj;
    data.a[joint] = li.act_inv_motion(&data.a[j.parent]) + vi.cross(&vj);
    data.v[joint] = vi;
}
