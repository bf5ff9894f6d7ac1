//! Frame placements: `⁰M_f = ⁰M_parent(f) · parentM_f`.

use crate::model::{Data, Model};
use crate::spatial::SE3;

/// World placements of every frame (`data.o_m_f`) from the joint placements of the last kinematics pass.
pub fn update_frame_placements(model: &Model, data: &mut Data) {
    for (k, f) in model.frames.iter().enumerate() {
        data.o_m_f[k] = data.o_m_i[f.parent_joint].compose(&f.placement);
    }
}

/// World placement of one frame at configuration `q`.
pub fn frame_placement(model: &Model, data: &mut Data, q: &[f64], frame: usize) -> SE3 {
    let f = &model.frames[frame];
    super::kinematics::forward_kinematics_chain(model, data, q, f.parent_joint);
    let m = data.o_m_i[f.parent_joint].compose(&f.placement);
    data.o_m_f[frame] = m;
    m
}
