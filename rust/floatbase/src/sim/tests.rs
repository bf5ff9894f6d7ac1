//! Physics tests of the simulator on the NAO and on simple bodies.

use super::*;
use crate::model::nao::{nao, standing_configuration};

fn pd(sim: &Sim, target: &[f64], kp: f64, kd: f64) -> Vec<f64> {
    sim.actuated_dofs().iter().map(|&k| {
        let qk = sim.model.dof_joint[k];
        let iq = sim.model.joints[qk].idx_q;
        kp * (target[iq] - sim.q()[iq]) - kd * sim.v()[k]
    }).collect()
}

fn sole_position(sim: &mut Sim, name: &str) -> Vec3 {
    let f = sim.model.frame_id(name).unwrap();
    let q = sim.q().to_vec();
    crate::algorithms::frame_placement(&sim.model, &mut sim.data, &q, f).trans
}

#[test]
fn nao_stands_still_under_joint_pd() {
    let mut sim = Sim::new(nao(), SimOptions::default()).unwrap();
    sim.reset_standing().unwrap();
    let target = standing_configuration(&sim.model);
    let base0 = Vec3::new(sim.q()[0], sim.q()[1], sim.q()[2]);
    let l0 = sole_position(&mut sim, "l_sole");
    let r0 = sole_position(&mut sim, "r_sole");
    let (mut max_pen, mut max_speed_late, mut max_drift): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for step in 0..10_000 {
        let tau = pd(&sim, &target, 20.0, 0.3);
        sim.step(&tau).unwrap();
        for c in sim.contacts() {
            max_pen = max_pen.max(-c.contact.distance);
        }
        let base = Vec3::new(sim.q()[0], sim.q()[1], sim.q()[2]);
        max_drift = max_drift.max((base - base0).norm());
        if step >= 500 {
            let vb = Vec3::new(sim.v()[0], sim.v()[1], sim.v()[2]).norm();
            max_speed_late = max_speed_late.max(vb);
        }
    }
    let slip_l = (sole_position(&mut sim, "l_sole") - l0).xy().norm();
    let slip_r = (sole_position(&mut sim, "r_sole") - r0).xy().norm();
    eprintln!("drift {max_drift:.2e} slip {slip_l:.2e} {slip_r:.2e} pen {max_pen:.2e} late speed {max_speed_late:.2e} ncontacts {}", sim.contacts().len());
    assert!(max_drift < 1e-3 && slip_l < 5e-4 && slip_r < 5e-4 && max_pen < 1e-3 && max_speed_late < 1e-3);
}
