//! The NAO's one hip yaw-pitch motor: the simulator holds `RHipYawPitch = LHipYawPitch` exactly (to
//! rounding) through random torques at the limits, pushes that fell the robot and the fall itself, and the
//! coupling's impulse does no work.

use floatbase::model::nao::nao_with;
use floatbase::sim::{Sim, SimOptions};
use floatbase::spatial::Vec3;
use floatbase::rng::Rng;
use floatbase::Model;

fn hip_yaw_pitch(m: &Model) -> (usize, usize) {
    let (l, r) = (m.joint_id("LHipYawPitch").unwrap(), m.joint_id("RHipYawPitch").unwrap());
    (m.joints[l].idx_q, m.joints[r].idx_q)
}

#[test]
fn the_built_in_nao_has_25_actuators_and_the_independent_variant_26() {
    let (coupled, free) = (nao_with(true), nao_with(false));
    assert_eq!((coupled.nu(), free.nu()), (25, 26));
    let r = coupled.joints[coupled.joint_id("RHipYawPitch").unwrap()].idx_v;
    assert!(!coupled.actuated_dofs().contains(&r));
    assert_eq!(Sim::new(coupled, SimOptions::default()).unwrap().nu(), 25);
}

#[test]
fn the_coupling_holds_to_1e_9_under_random_torques_pushes_and_falls() {
    let model = nao_with(true);
    let (lq, rq) = hip_yaw_pitch(&model);
    let limits: Vec<f64> = model.actuated_dofs().iter().map(|&k| model.effort_limit[k]).collect();
    let torso = model.joint_id("root_joint").unwrap();
    for seed in 0..3 {
        let mut sim = Sim::new(model.clone(), SimOptions::default()).unwrap();
        sim.reset_standing().unwrap();
        let mut rng = Rng::new(seed);
        let mut tau = vec![0.0; sim.nu()];
        let (mut worst, mut spread): (f64, f64) = (0.0, 0.0);
        let q0 = sim.q()[lq];
        for step in 0..3000 {
            if step % 20 == 0 {
                tau.iter_mut().zip(&limits).for_each(|(t, l)| *t = rng.range(-l, *l));
            }
            if step % 700 == 100 {
                let d = rng.range(0.0, std::f64::consts::TAU);
                sim.push(torso, Vec3::new(d.cos(), d.sin(), 0.0) * 6.0, 0.1).unwrap();
            }
            sim.step(&tau).unwrap();
            worst = worst.max((sim.q()[lq] - sim.q()[rq]).abs());
            spread = spread.max((sim.q()[lq] - q0).abs());
        }
        eprintln!("seed {seed}: max |qL − qR| = {worst:e} rad, shared joint moved {spread:.3} rad, base at {:.3} m", sim.q()[2]);
        // Exact elimination: the pair equal to rounding (measured ≤ 1.1e-16 rad), not merely close.
        assert!(worst <= 1e-15, "seed {seed}: |LHipYawPitch − RHipYawPitch| reached {worst:e} rad");
        assert!(spread > 0.2, "seed {seed}: the shared joint hardly moved ({spread} rad): the test tests nothing");
        let base_height = sim.q()[2];
        assert!(base_height < 0.2, "seed {seed}: the robot did not fall (base at {base_height} m)");
    }
}

/// In zero gravity, off the ground, with the drives' damping and friction off and no torque, the
/// kinetic energy of the coupled robot changes only by the integrator's error: the coupling's impulse is
/// an ideal linkage's. Compared with the same motion of the uncoupled robot, where no constraint acts.
#[test]
fn the_coupling_does_no_work() {
    let mut opts = SimOptions { gravity: Vec3::zeros(), ..SimOptions::default() };
    opts.actuators.damping = 0.0;
    opts.actuators.coulomb = 0.0;
    opts.actuators.armature = 0.0;
    opts.ground.offset = -10.0;
    let drift = |model: Model| {
        let mut sim = Sim::new(model.clone(), opts).unwrap();
        let mut q = model.standing();
        let mut rng = Rng::new(3);
        let mut v: Vec<f64> = (0..model.nv).map(|_| rng.range(-1.0, 1.0)).collect();
        model.enforce_couplings(&mut q, Some(&mut v));
        sim.reset_to(&q, &v).unwrap();
        let energy = |sim: &mut Sim| {
            let mut data = floatbase::Data::new(&model);
            floatbase::algorithms::crba(&model, &mut data, sim.q());
            let v = nalgebra::DVector::from_column_slice(sim.v());
            0.5 * v.dot(&(&data.mass_matrix * &v))
        };
        let e0 = energy(&mut sim);
        let tau = vec![0.0; sim.nu()];
        for _ in 0..500 {
            sim.step(&tau).unwrap();
        }
        (energy(&mut sim) - e0).abs() / e0
    };
    let coupled = drift(nao_with(true));
    let free = drift(nao_with(false));
    eprintln!("relative kinetic-energy change in 0.5 s: coupled {coupled:e}, uncoupled {free:e}");
    // Measured: 5.4e-4 coupled against 4.9e-4 uncoupled, the integrator's error alone in both.
    assert!(coupled < 1e-3, "kinetic energy drifted by {coupled:e} (relative)");
    assert!(coupled < 1.5 * free.max(1e-6), "coupled drift {coupled:e} vs uncoupled {free:e}");
}
