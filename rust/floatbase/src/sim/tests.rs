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

/// The world momentum is kept over 1000 steps of random torques in free flight: what step 5's correction
/// is built to do (so this checks the correction and the momentum it aims at, not the dynamics; the next
/// test checks that the correction is only the integrator's error).
#[test]
fn momentum_is_conserved_in_free_flight_without_gravity() {
    let options = SimOptions { gravity: Vec3::zeros(), joint_stops: false, ..SimOptions::default() };
    let mut sim = Sim::new(nao(), options).unwrap();
    let mut rng = Rng::new(3);
    let mut q = standing_configuration(&sim.model);
    q[2] = 10.0; // far above the ground
    let v: Vec<f64> = (0..sim.model.nv).map(|_| rng.range(-1.0, 1.0)).collect();
    sim.reset_to(&q, &v).unwrap();
    // (reset_to makes the velocities keep the hip yaw-pitch coupling)
    let (q, v) = (sim.q().to_vec(), sim.v().to_vec());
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

/// The momentum the simulator keeps exactly (above) is kept by a correction of the base velocity at the
/// end of each step; that correction must be the integrator's error, not a wrong dynamics hidden: in
/// free flight it shrinks with the step like dt² (halving dt quarters it), and is small against |h|.
#[test]
fn the_momentum_correction_is_the_integrators_second_order_error() {
    let worst = |dt: f64| {
        let options = SimOptions { dt, gravity: Vec3::zeros(), joint_stops: false, ..SimOptions::default() };
        let mut sim = Sim::new(nao(), options).unwrap();
        let mut rng = Rng::new(3);
        let mut q = standing_configuration(&sim.model);
        q[2] = 10.0;
        let v: Vec<f64> = (0..sim.model.nv).map(|_| rng.range(-1.0, 1.0)).collect();
        sim.reset_to(&q, &v).unwrap();
        let (q, v) = (sim.q().to_vec(), sim.v().to_vec());
        let h = world_momentum(&sim.model, &mut sim.data, &q, &v).0.to_vec6().norm();
        let tau = vec![0.0; sim.nu()];
        let mut worst = 0.0f64;
        for _ in 0..(0.2 / dt).round() as usize {
            sim.step(&tau).unwrap();
            worst = worst.max(sim.last_momentum_correction());
        }
        worst / h
    };
    let (coarse, fine) = (worst(1e-3), worst(5e-4));
    eprintln!("largest momentum correction a step, relative to |h|: {coarse:.2e} at 1 ms, {fine:.2e} at 0.5 ms");
    assert!(coarse > 0.0 && coarse < 1e-4, "{coarse:e}");
    let order = (coarse / fine).log2();
    assert!((1.7..2.3).contains(&order), "the correction shrinks as dt^{order:.2}, not dt^2");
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

// --- the position drive -----------------------------------------------------------------------------------

/// One revolute joint about z on a fixed base, its link's COM on the axis (no gravity torque), with
/// rotational inertia `izz` about the axis; effort limit 5 N·m, velocity limit 100 rad/s.
fn turntable(izz: f64) -> Model {
    let urdf = format!(
        r#"<robot name="turntable"><link name="base"/>
        <joint name="spin" type="revolute"><parent link="base"/><child link="disc"/><axis xyz="0 0 1"/>
        <limit lower="-3" upper="3" effort="5" velocity="100"/></joint>
        <link name="disc"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="{izz}" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>"#
    );
    Model::from_urdf_str(&urdf, false).unwrap()
}

fn position_options() -> SimOptions {
    let mut o = SimOptions { gravity: Vec3::zeros(), ..SimOptions::default() };
    o.actuators.drive = Drive::Position;
    o.actuators.coulomb = 0.0; // linear: the analytic response holds
    o
}

/// The step response of `I ẍ + c ẋ + kp x = kp` from rest (underdamped, ζ < 1).
fn second_order_step(kp: f64, c: f64, inertia: f64, t: f64) -> f64 {
    let wn = (kp / inertia).sqrt();
    let z = c / (2.0 * (kp * inertia).sqrt());
    let wd = wn * (1.0 - z * z).sqrt();
    1.0 - (-z * wn * t).exp() * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin())
}

/// The 10 %–90 % rise time, the overshoot (fraction of the step) and the final value of a unit step
/// response sampled every `dt` (samples at `dt, 2 dt, …`).
fn step_metrics(x: &[f64], dt: f64) -> (f64, f64, f64) {
    let first = |level: f64| x.iter().position(|&v| v >= level).unwrap() as f64 * dt;
    let peak = x.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    (first(0.9) - first(0.1), peak - 1.0, *x.last().unwrap())
}

#[test]
fn a_position_step_follows_the_second_order_response_of_the_gains() {
    // A heavy disc (0.1 kg·m², e.g. an arm with a load) under the default gains: I = 0.105 kg·m² with the
    // armature, c = kd + damping = 1.05 N·m·s/rad, kp = 21.1 N·m/rad: ωn = 14.2 rad/s, ζ = 0.35.
    let izz = 0.1;
    let o = position_options();
    let mut sim = Sim::new(turntable(izz), o).unwrap();
    let a = o.actuators;
    let (inertia, c) = (izz + a.armature, a.kd + a.damping);
    let step = 0.1; // kp · 0.1 = 2.1 N·m < 5 N·m, and |q̇| < 2 rad/s: neither limit is reached
    let n = 2000;
    let x: Vec<f64> = (0..n).map(|_| { sim.step(&[step]).unwrap(); sim.q()[0] / step }).collect();
    let theory: Vec<f64> = (1..=n).map(|k| second_order_step(a.kp, c, inertia, k as f64 * o.dt)).collect();
    let worst = x.iter().zip(&theory).map(|(s, t)| (s - t).abs()).fold(0.0, f64::max);
    let (rise, overshoot, end) = step_metrics(&x, o.dt);
    let (rise_t, overshoot_t, end_t) = step_metrics(&theory, o.dt);
    let (wn, z) = ((a.kp / inertia).sqrt(), c / (2.0 * (a.kp * inertia).sqrt()));
    assert!((overshoot_t - (-std::f64::consts::PI * z / (1.0 - z * z).sqrt()).exp()).abs() < 1e-3);
    eprintln!("ζ {z:.3} ωn {wn:.2}: worst {worst:.2e}, rise {rise:.4} s (theory {rise_t:.4}), overshoot {overshoot:.4} ({overshoot_t:.4}), end {end:.6} ({end_t:.6})");
    // The scheme is first order: the implicit PD adds ≈ ωn dt / 4 = 0.0035 to ζ, which moves the
    // overshoot by |d overshoot / dζ| · 0.0035 ≈ 1.2 · 0.0035 ≈ 0.004; allow twice that, and 1 % of the
    // step along the whole response. Without gravity or Coulomb friction it settles on the target.
    let tol_z = wn * o.dt / 4.0;
    let slope = overshoot_t * std::f64::consts::PI / (1.0 - z * z).powf(1.5);
    assert!(worst < 0.01, "{worst}");
    assert!((overshoot - overshoot_t).abs() < 2.0 * slope * tol_z, "{overshoot} vs {overshoot_t}");
    assert!((rise - rise_t).abs() < 0.02 * rise_t, "{rise} vs {rise_t}");
    assert!((end - 1.0).abs() < 1e-4 && (end_t - 1.0).abs() < 1e-4);
}

/// From rest (no damping, no friction, so no passive torque), the torque the drive delivered in one step:
/// `τ = I Δq̇ / dt`.
fn delivered_torque(sim: &mut Sim, izz: f64, target: f64) -> f64 {
    sim.reset_to(&[0.0], &[0.0]).unwrap();
    sim.step(&[target]).unwrap();
    sim.v()[0] * (izz + sim.options().actuators.armature) / sim.options().dt
}

#[test]
fn the_stiffness_caps_the_drive_torque_at_its_fraction_of_the_effort_limit() {
    let izz = 0.1;
    let mut o = position_options();
    o.actuators.damping = 0.0;
    let mut sim = Sim::new(turntable(izz), o).unwrap();
    assert_eq!(sim.stiffness(), &[1.0]);
    // A large error: kp · 2 = 42 N·m is capped at 5 N·m (stiffness 1), 2.5 N·m (0.5), 0 (0).
    for (s, cap) in [(1.0, 5.0), (0.5, 2.5), (0.0, 0.0), (1.0, 5.0)] {
        sim.set_stiffness(&[s]).unwrap();
        let tau = delivered_torque(&mut sim, izz, 2.0);
        assert!((tau - cap).abs() < 1e-12, "stiffness {s}: {tau}");
        assert!((delivered_torque(&mut sim, izz, -2.0) + cap).abs() < 1e-12);
    }
    // A small error stays below the cap: from rest the implicit PD gives kp e / (1 + dt (kd + dt kp / 2) / I).
    sim.set_stiffness(&[0.5]).unwrap();
    let a = o.actuators;
    let expected = a.kp * 0.05 / (1.0 + o.dt * (a.kd + 0.5 * o.dt * a.kp) / (izz + a.armature));
    assert!((delivered_torque(&mut sim, izz, 0.05) - expected).abs() < 1e-12);
    // Bad values change nothing.
    assert!(sim.set_stiffness(&[1.5]).is_err() && sim.set_stiffness(&[f64::NAN]).is_err() && sim.set_stiffness(&[0.5, 0.5]).is_err());
    assert_eq!(sim.stiffness(), &[0.5]);
    let mut torque = Sim::new(turntable(izz), SimOptions::default()).unwrap();
    assert!(torque.set_stiffness(&[0.5]).is_err());
}

#[test]
fn a_continuous_joint_turns_to_its_target_the_shorter_way() {
    let urdf = r#"<robot name="wheel"><link name="base"/>
        <joint name="spin" type="continuous"><parent link="base"/><child link="disc"/><axis xyz="0 0 1"/><limit effort="5" velocity="100"/></joint>
        <link name="disc"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>"#;
    let mut sim = Sim::new(Model::from_urdf_str(urdf, false).unwrap(), position_options()).unwrap();
    sim.reset_to(&[3.0f64.cos(), 3.0f64.sin()], &[0.0]).unwrap();
    assert!((sim.targets()[0] - 3.0).abs() < 1e-12);
    sim.step(&[-3.0]).unwrap();
    assert!(sim.v()[0] > 0.0); // through π, 0.28 rad, not back through 0, 6 rad
    for _ in 0..1000 {
        sim.step(&[-3.0]).unwrap();
    }
    let angle = sim.q()[1].atan2(sim.q()[0]);
    assert!((angle + 3.0).abs() < 1e-3, "{angle}");
}

#[test]
fn stiffness_zero_leaves_the_joints_free_as_zero_torque_does() {
    let mut o = SimOptions::default();
    let mut limp = Sim::new(nao(), o).unwrap();
    o.actuators.drive = Drive::Position;
    let mut free = Sim::new(nao(), o).unwrap();
    for sim in [&mut limp, &mut free] {
        sim.reset_standing().unwrap();
    }
    free.set_stiffness(&vec![0.0; free.nu()]).unwrap();
    let mut rng = Rng::new(5);
    for _ in 0..1500 {
        let targets: Vec<f64> = (0..free.nu()).map(|_| rng.range(-1.0, 1.0)).collect();
        free.step(&targets).unwrap();
        limp.step(&vec![0.0; limp.nu()]).unwrap();
        assert!(free.q().iter().zip(limp.q()).all(|(a, b)| a.to_bits() == b.to_bits()));
    }
    assert!(free.q()[2] < 0.2, "it fell: base height {}", free.q()[2]);
}

#[test]
fn position_drive_runs_replay_bit_for_bit_with_their_stiffness() {
    let o = SimOptions { actuators: ActuatorOptions { drive: Drive::Position, ..ActuatorOptions::default() }, fsr_noise: 0.1, ..SimOptions::default() };
    let run = |sim: &mut Sim, seed: u64| -> Vec<f64> {
        let mut rng = Rng::new(seed);
        let base = sim.targets().to_vec();
        let mut out = Vec::new();
        for k in 0..400 {
            if k % 10 == 0 {
                // A DCM cycle: new targets and stiffness every 10 ms, held in between.
                let s: Vec<f64> = (0..sim.nu()).map(|_| rng.range(0.3, 1.0)).collect();
                sim.set_stiffness(&s).unwrap();
            }
            let t: Vec<f64> = base.iter().map(|b| b + 0.05 * (k / 10) as f64 * 0.01).collect();
            sim.step(&t).unwrap();
            out.extend_from_slice(sim.q());
            out.extend(sim.fsr());
        }
        out
    };
    let mut a = Sim::new(nao(), o).unwrap();
    let mut b = Sim::new(nao(), o).unwrap();
    a.reset_standing().unwrap();
    b.reset_standing().unwrap();
    assert_eq!(run(&mut a, 1), run(&mut b, 1));
    let snapshot = a.get_state();
    let first = run(&mut a, 2);
    a.set_stiffness(&vec![0.1; a.nu()]).unwrap();
    a.set_state(&snapshot).unwrap();
    assert_eq!(a.stiffness(), snapshot.stiffness.as_slice());
    let again = run(&mut a, 2);
    assert!(first.iter().zip(&again).all(|(x, y)| x.to_bits() == y.to_bits()));
    let mut bad = snapshot.clone();
    bad.stiffness[0] = 2.0;
    assert!(a.set_state(&bad).is_err());
    bad.stiffness.pop();
    assert!(a.set_state(&bad).is_err());
}

#[test]
fn the_standing_nao_holds_its_posture_under_the_position_drive() {
    let o = SimOptions { actuators: ActuatorOptions { drive: Drive::Position, ..ActuatorOptions::default() }, ..SimOptions::default() };
    let mut sim = Sim::new(nao(), o).unwrap();
    sim.reset_standing().unwrap();
    let (q0, targets) = (sim.q().to_vec(), sim.targets().to_vec());
    for _ in 0..5000 {
        sim.step(&targets).unwrap();
    }
    let sag = q0[2] - sim.q()[2];
    let worst = sim.actuated_dofs().iter().zip(&targets).map(|(&k, t)| (sim.q()[k + 1] - t).abs()).fold(0.0, f64::max);
    let speed = sim.v().iter().fold(0.0f64, |m, x| m.max(x.abs()));
    eprintln!("after 5 s: base {sag:.4} m lower, worst joint error {worst:.4} rad, {} contacts, |v| {speed:.1e}", sim.contacts().len());
    // Measured: 0.44 mm, 0.0172 rad (docs/simulator.md): bounds at about twice that, and at rest.
    assert!(sag.abs() < 1e-3, "base {sag} m lower");
    assert!(worst < 0.035, "worst joint error {worst} rad");
    assert!(speed < 1e-3, "not at rest: |v| up to {speed}");
    assert!(sim.contacts().len() >= 8);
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
