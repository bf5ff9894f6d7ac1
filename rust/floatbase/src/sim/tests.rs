//! Physics tests of the simulator on the NAO and on simple bodies.

use super::*;
use crate::model::nao::{nao, standing_configuration};
use crate::rng::Rng;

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

fn box_model(mass: f64, half: [f64; 3]) -> Model {
    let urdf = format!(
        r#"<robot name="box"><link name="box"><inertial><mass value="{mass}"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
        <collision><geometry><box size="{} {} {}"/></geometry></collision></link></robot>"#,
        2.0 * half[0],
        2.0 * half[1],
        2.0 * half[2]
    );
    Model::from_urdf_str(&urdf, true).unwrap()
}

/// Displacement along the slope after 1 s for a box resting on a plane tilted by `theta`.
fn box_slide(theta: f64, mu: f64) -> (f64, f64) {
    let options = SimOptions { ground: Ground::tilted_about_x(theta), friction: mu, ..SimOptions::default() };
    let mut sim = Sim::new(box_model(1.0, [0.1, 0.1, 0.05]), options).unwrap();
    // Box aligned with the slope, resting on it.
    let half = nalgebra::UnitQuaternion::from_axis_angle(&Vec3::x_axis(), theta);
    let mut q = sim.model.neutral();
    q[3..7].copy_from_slice(&[half.i, half.j, half.k, half.w]);
    let q = sim.on_ground(&q);
    let v = vec![0.0; 6];
    sim.reset_to(&q, &v).unwrap();
    let p0 = Vec3::new(q[0], q[1], q[2]);
    let mut max_cone: f64 = 0.0;
    for _ in 0..1000 {
        sim.step(&[]).unwrap();
        for c in sim.contacts() {
            let fn_ = c.force.dot(&c.normal);
            let ft = (c.force - c.normal * fn_).norm();
            max_cone = max_cone.max(ft - mu * fn_);
        }
    }
    let p1 = Vec3::new(sim.q()[0], sim.q()[1], sim.q()[2]);
    (-(p1 - p0).y, max_cone) // the slope descends towards +y... measured as |Δ| along it
}

#[test]
fn a_box_holds_below_and_slides_above_the_friction_angle() {
    let mu: f64 = 0.5;
    let critical = mu.atan();
    for (dtheta, slides) in [(-0.035, false), (0.035, true)] {
        let (d, cone) = box_slide(critical + dtheta, mu);
        assert!(cone < 1e-9, "contact force outside the cone by {cone}");
        if slides {
            assert!(d.abs() > 0.01, "should slide at {:.1}°: moved {d}", (critical + dtheta).to_degrees());
        } else {
            assert!(d.abs() < 1e-4, "should hold at {:.1}°: moved {d}", (critical + dtheta).to_degrees());
        }
    }
}

#[test]
fn momentum_is_conserved_in_free_flight_without_gravity() {
    let options = SimOptions { gravity: Vec3::zeros(), joint_stops: false, ..SimOptions::default() };
    let mut sim = Sim::new(nao(), options).unwrap();
    let mut rng = Rng::new(3);
    let mut q = standing_configuration(&sim.model);
    q[2] = 10.0; // far above the ground
    let v: Vec<f64> = (0..sim.model.nv).map(|_| rng.range(-1.0, 1.0)).collect();
    sim.reset_to(&q, &v).unwrap();
    let h0 = world_momentum(&sim.model, &mut sim.data, &q, &v).0.to_vec6();
    for _ in 0..1000 {
        let tau: Vec<f64> = (0..sim.nu()).map(|_| rng.range(-0.5, 0.5)).collect();
        sim.step(&tau).unwrap();
    }
    let (q1, v1) = (sim.q().to_vec(), sim.v().to_vec());
    let h1 = world_momentum(&sim.model, &mut sim.data, &q1, &v1).0.to_vec6();
    let drift = (h1 - h0).norm() / h0.norm();
    assert!(drift < 1e-9, "momentum drift {drift:e}");
}

#[test]
fn state_snapshots_replay_bit_for_bit() {
    let mut sim = Sim::new(nao(), SimOptions { fsr_noise: 0.1, ..SimOptions::default() }).unwrap();
    sim.reset_standing().unwrap();
    let target = standing_configuration(&sim.model);
    for _ in 0..200 {
        let tau = pd(&sim, &target, 20.0, 0.3);
        sim.step(&tau).unwrap();
    }
    sim.push(1, Vec3::new(2.0, 0.0, 0.0), 0.1).unwrap();
    let snapshot = sim.get_state();
    let run = |sim: &mut Sim| -> Vec<f64> {
        let mut out = Vec::new();
        for _ in 0..300 {
            let tau = pd(sim, &target, 20.0, 0.3);
            sim.step(&tau).unwrap();
            out.extend_from_slice(sim.q());
            out.extend(sim.fsr());
        }
        out
    };
    let a = run(&mut sim);
    sim.set_state(&snapshot).unwrap();
    let b = run(&mut sim);
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
}

// --- options and the model through their setters ---------------------------------------------------------

#[test]
fn gravity_set_through_the_options_moves_the_dynamics_and_the_imu_together() {
    let mut sim = Sim::new(nao(), SimOptions::default()).unwrap();
    let mut q = standing_configuration(sim.model());
    q[2] = 10.0; // in the air
    let nv = sim.model().nv;
    let moon = Vec3::new(0.0, 0.0, -1.62);
    sim.set_options(SimOptions { gravity: moon, ..*sim.options() }).unwrap();
    assert_eq!(sim.model().gravity, moon);
    sim.reset_to(&q, &vec![0.0; nv]).unwrap();
    let nu = sim.nu();
    sim.step(&vec![0.0; nu]).unwrap();
    // Free fall from rest: the base falls at the new g (its velocity, in the base frame, is upright).
    assert!((sim.v()[2] - moon.z * sim.options().dt).abs() < 1e-9, "{}", sim.v()[2]);
    // A falling IMU reads no specific force.
    let acc = sim.imu().unwrap().accelerometer;
    assert!(acc.norm() < 1e-6, "{acc:?}");
}

#[test]
fn invalid_options_and_inertias_are_refused_and_change_nothing() {
    let mut sim = Sim::new(nao(), SimOptions::default()).unwrap();
    let before = *sim.options();
    for bad in [
        SimOptions { friction: -0.1, ..before },
        SimOptions { friction: f64::NAN, ..before },
        SimOptions { dt: 0.0, ..before },
        SimOptions { gravity: Vec3::new(0.0, 0.0, f64::INFINITY), ..before },
        SimOptions { actuators: ActuatorOptions { kp: -1.0, ..before.actuators }, ..before },
        SimOptions { actuators: ActuatorOptions { coulomb_velocity: 0.0, ..before.actuators }, ..before },
    ] {
        let e = sim.set_options(bad).unwrap_err();
        assert!(matches!(e, SimError::Invalid(_)));
        assert!(Sim::new(nao(), bad).is_err());
    }
    assert_eq!(sim.set_options(SimOptions { friction: -0.1, ..before }).unwrap_err().to_string(), "friction must be a finite number >= 0, got -0.1");
    assert_eq!(*sim.options(), before);
    let y = sim.model().inertias[3];
    let nj = sim.model().njoints();
    for (j, bad) in [(3, Inertia { mass: -1.0, ..y }), (3, Inertia { mass: f64::NAN, ..y }), (3, Inertia::from_com(1.0, Vec3::zeros(), -Mat3::identity())), (0, y), (nj, y)] {
        assert!(sim.set_inertia(j, bad).is_err());
    }
    assert_eq!(sim.model().inertias[3], y);
    let heavier = Inertia::from_com(2.0 * y.mass, y.com(), 2.0 * y.rot_com());
    sim.set_inertia(3, heavier).unwrap();
    assert_eq!(sim.model().inertias[3], heavier);
}
