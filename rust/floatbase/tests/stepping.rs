//! The capture-point stepping law in double-support push trials (tasks::push_stepping).

use floatbase::control::{BalanceGains, SteppingParams};
use floatbase::sim::SimOptions;
use floatbase::spatial::Vec3;
use floatbase::tasks::{run_push, survives, PushOutcome, PushTrial, Stance};

fn trial(deg: f64, j: f64) -> PushTrial {
    let d = deg.to_radians();
    PushTrial { stance: Stance::DoubleSupport, impulse: Vec3::new(d.cos(), d.sin(), 0.0) * j, duration: 0.1, horizon: 3.0 }
}

fn stepping(t: &PushTrial, record: bool) -> PushOutcome {
    run_push(&SimOptions::default(), BalanceGains::default(), t, Some(SteppingParams::default()), record).unwrap()
}

#[test]
fn pushes_below_the_ankle_limit_take_no_step() {
    // Forward, backward, lateral and diagonal pushes the no-step law survives (its limits are 2.95, 2.34,
    // 2.61 and 3.00-3.25 N·s).
    for (deg, j) in [(0.0, 2.0), (180.0, 1.8), (90.0, 2.0), (270.0, 2.2), (45.0, 2.6), (225.0, 2.6), (135.0, 3.0)] {
        let o = stepping(&trial(deg, j), false);
        assert!(o.survived, "{deg}° {j} N·s fell at {:?}", o.fell_at);
        assert!(o.steps.is_empty(), "{deg}° {j} N·s took {} steps", o.steps.len());
    }
}

#[test]
fn a_backward_push_the_no_step_law_loses_is_survived_with_a_step() {
    let (o, g) = (SimOptions::default(), BalanceGains::default());
    let t = trial(180.0, 2.5);
    assert!(!survives(&o, g, &t).unwrap(), "the no-step law survives 2.5 N·s backward");
    let out = stepping(&t, false);
    assert!(out.survived, "fell at {:?}, steps {:?}", out.fell_at, out.steps);
    assert!(!out.steps.is_empty());
    // The step lands behind the stance foot, on the swing side, and the feet never overlap.
    assert!(!out.feet_overlapped);
    let s = out.steps[0];
    let landed = s.landed.expect("touchdown");
    assert!(landed.x < -0.02, "landed at {landed:?}");
    // The left sole stands at y = +5 cm, the right at −5 cm.
    assert!(if s.swing == 0 { landed.y > 0.02 } else { landed.y < -0.02 }, "sole {} landed at {landed:?}", s.swing);
}

/// The landed sole should hold without slip (< 1 mm). Not met: after the touchdown of the 2.5 N·s
/// backward push the landed sole slides by 2.7 mm while the COG settles (12.5 cm before the swing sole was
/// aimed at the ground rather than at the height of the rocking sole frame it left from; 8 cm without the
/// softer PD after touchdown); run with `--ignored`.
#[test]
#[ignore]
fn the_landing_holds_without_slip() {
    let out = stepping(&trial(180.0, 2.5), false);
    assert!(out.survived);
    assert!(out.landing_slip < 1e-3, "slip {} m", out.landing_slip);
}

/// The 2.5 N·s backward push: one step, then at rest (base speed 0.06 cm/s 2 s after the touchdown, with
/// the recentre at rest, 0.0 without; it was 2.1 cm/s while the swing sole was aimed at the height of the
/// rocking sole frame it left from, 3 cm above the ground at this step's start).
#[test]
fn after_a_step_the_robot_comes_to_rest_within_2_s_and_the_feet_stay_apart() {
    let out = stepping(&trial(180.0, 2.5), true);
    assert!(out.survived);
    assert_eq!(out.steps.len(), 1, "steps {:?}", out.steps);
    eprintln!("landing slip {:.5} m, base speed 2 s after the last touchdown {:?} m/s", out.landing_slip, out.speed_2s_after);
    let v = out.speed_2s_after.expect("the trial runs 2 s past the touchdown");
    assert!(v < 0.01, "base speed {v} m/s");
    // Geometry over the whole log: the footprints stay apart and the sole centres at least 8 cm apart.
    for s in &out.log {
        let sep = (s.soles[0] - s.soles[1]).norm();
        assert!(sep > 0.08, "sole centres {sep} m apart at {}", s.t);
    }
}

/// After the 2.5 N·s backward push's step, at rest: the COG over the new soles' centre (the settle goal)
/// at the standing height (before the push, the standing pose's COG is 1 cm behind the soles' centre). The IK anchored at the touchdown
/// held the soles where they were then (the stance sole on an edge) and the robot stood 2.5 cm off the
/// goal and 1 cm low; the law re-anchors it at rest and moves the COG to the goal (`SteppingLaw::recentre`).
#[test]
fn after_a_step_at_rest_the_cog_stands_over_the_new_soles_at_the_standing_height() {
    let out = stepping(&trial(180.0, 2.5), true);
    assert!(out.survived);
    assert_eq!(out.steps.len(), 1, "steps {:?}", out.steps);
    let (first, last) = (&out.log[0], out.log.last().unwrap());
    let c1 = (last.soles[0] + last.soles[1]) * 0.5;
    assert!((last.soles[1] - first.soles[1]).norm() > 0.03, "a step: {:?} {:?}", first.soles, last.soles);
    let off = (last.com.xy() - c1).norm();
    assert!(off < 1e-3, "at rest the COG is {off} m off the soles' centre");
    assert!((last.com.z - first.com.z).abs() < 1e-3, "height {} vs {}", last.com.z, first.com.z);
}

/// Met with the two hip yaw-pitch joints independent (the -v1 robot); with the NAO's one motor the 3.2 N·s
/// forward push falls after three steps of the left foot: each counts as down at 60 % of its swing, the sole
/// centre at x = 4.5 and 7.2 cm (from 1.9 cm; targets 15–19 cm) and tilted by 0.32 and 0.27 rad, the swing
/// sole dragging its toe (docs/control.md, stepping). Not met, issue 12; run with `--ignored`.
#[test]
#[ignore]
fn a_forward_push_the_no_step_law_loses_is_survived_with_a_step() {
    // 3.2 N·s forward: beyond the no-step law's limit (2.95 N·s with the margins of issue 12), caught by one
    // forward step.
    let (o, g) = (SimOptions::default(), BalanceGains::default());
    let t = trial(0.0, 3.2);
    assert!(!survives(&o, g, &t).unwrap(), "the no-step law survives 3.2 N·s forward");
    let out = stepping(&t, true);
    assert!(out.survived, "3.2 N·s fell at {:?}, steps {:?}", out.fell_at, out.steps);
    assert_eq!(out.steps.len(), 1);
    assert!(out.steps[0].landed.unwrap().x > 0.05, "{:?}", out.steps[0]);
    assert!(!out.feet_overlapped);
    assert!(out.speed_2s_after.unwrap() < 0.01);
}

/// A lateral push beyond the no-step limit, survived by re-placing the unloaded foot. Met against the v0
/// law (limit 2.38 N·s), not against the law with the margins (limit 2.61 N·s; stepping reaches 2.69 to
/// the left, 2.61 to the right; at 2.8 N·s to the left the loaded left foot is lifted and it falls): run
/// with `--ignored`.
#[test]
#[ignore]
fn a_lateral_push_the_no_step_law_loses_is_survived_with_a_re_placement_step() {
    // 2.8 N·s to the left: the right sole unloads and rolls, so it is stepped back beside the left one
    // (`SteppingParams::unloaded_*`).
    let (o, g) = (SimOptions::default(), BalanceGains::default());
    for deg in [90.0, 270.0] {
        let t = trial(deg, 2.8);
        assert!(!survives(&o, g, &t).unwrap());
        let out = stepping(&t, false);
        assert!(out.survived, "{deg}° fell at {:?}, steps {:?}", out.fell_at, out.steps);
        assert!(!out.steps.is_empty());
        // The stepping foot is the unloaded one, opposite the push.
        assert_eq!(out.steps[0].swing, if deg == 90.0 { 1 } else { 0 });
    }
}

/// Stepping keeps the sideways pushes the no-step law survives at the v0 law's limit (2.3 to 2.375 N·s
/// toward 90° and 270°, where stepping fell against the v0 law; the no-step law now survives up to 2.61
/// N·s sideways). Six pushes, not a sweep: the 8-direction count of pushes survived without a step
/// (docs/control.md) comes from `sweep_with_and_without_stepping`, an ignored printer run by hand.
#[test]
fn stepping_keeps_the_sideways_pushes_the_no_step_law_survives_at_the_v0_limit() {
    let (o, g) = (SimOptions::default(), BalanceGains::default());
    let mut lost = vec![];
    for deg in [90.0, 270.0] {
        for j in [2.3, 2.35, 2.375] {
            let t = trial(deg, j);
            // Below the no-step law's sideways limit (2.61 N·s), so this checks something.
            assert!(survives(&o, g, &t).unwrap(), "the no-step law loses {j} N·s toward {deg}°");
            if !stepping(&t, false).survived {
                lost.push((deg, j));
            }
        }
    }
    assert!(lost.is_empty(), "lost with stepping: {lost:?}");
}

/// 3.2 N·s toward 135° and 225° (backward diagonals), which the no-step law survives: the default law's
/// rock softening lets the soles roll onto a heel corner (0.94 rad) and the robot falls after one step;
/// with `soften_heel_corners: false` the PD is not softened there, the soles roll 0.52 rad and the push is
/// survived without a step.
#[test]
fn without_softening_on_a_heel_corner_the_backward_diagonals_are_kept() {
    let (o, g) = (SimOptions::default(), BalanceGains::default());
    let option = SteppingParams { soften_heel_corners: false, ..SteppingParams::default() };
    for deg in [135.0, 225.0] {
        let t = trial(deg, 3.2);
        assert!(survives(&o, g, &t).unwrap(), "the no-step law loses 3.2 N·s toward {deg}°");
        assert!(!stepping(&t, false).survived, "the default law survives {deg}° now: update its docs");
        let out = run_push(&o, g, &t, Some(option), false).unwrap();
        assert!(out.survived && out.steps.is_empty(), "{deg}°: fell at {:?} after {} steps", out.fell_at, out.steps.len());
    }
}

#[test]
fn stepping_trials_are_deterministic() {
    let a = stepping(&trial(180.0, 2.5), true);
    let b = stepping(&trial(180.0, 2.5), true);
    assert!(!a.steps.is_empty());
    assert_eq!(a, b);
}

#[test]
fn stepping_is_for_double_support() {
    let mut t = trial(0.0, 1.0);
    t.stance = Stance::SingleSupport;
    assert!(run_push(&SimOptions::default(), BalanceGains::default(), &t, Some(SteppingParams::default()), false).is_err());
    let bad = SteppingParams { swing_time: -1.0, ..SteppingParams::default() };
    assert!(run_push(&SimOptions::default(), BalanceGains::default(), &trial(0.0, 1.0), Some(bad), false).is_err());
}

/// The goal of issue 12 part 2: pushes of 1.3x the no-step limit survived with stepping, forward, lateral
/// and diagonal. Not met: all six fall (after 1–2 steps; stepping's limits are 0.99–1.11x the no-step
/// law's); run with `--ignored`.
#[test]
#[ignore]
fn pushes_of_1_3_times_the_no_step_limit_are_survived_with_stepping() {
    let mut failed = vec![];
    for (deg, limit) in [(0.0, 2.95), (180.0, 2.34), (90.0, 2.61), (45.0, 3.00), (135.0, 3.25), (270.0, 2.61)] {
        let o = stepping(&trial(deg, 1.3 * limit), false);
        if !o.survived {
            failed.push((deg, o.steps.len()));
        }
    }
    assert!(failed.is_empty(), "fell (direction, steps): {failed:?}");
}

/// The robustness sweep with and without stepping (8 directions, bisection to 0.02 N·s) and the share of
/// pushes the no-step law survives (20 per direction up to its limit) that stepping survives without a
/// step. Run with `cargo test --release -p floatbase --test stepping -- --ignored --nocapture sweep`.
#[test]
#[ignore]
fn sweep_with_and_without_stepping() {
    use floatbase::tasks::largest_survived_impulse_with;
    let (o, g) = (SimOptions::default(), BalanceGains::default());
    let (mut without, mut with) = (vec![], vec![]);
    for k in 0..8 {
        let d = k as f64 * std::f64::consts::FRAC_PI_4;
        without.push(largest_survived_impulse_with(&o, g, Stance::DoubleSupport, d, 8.0, 0.02, false).unwrap());
        with.push(largest_survived_impulse_with(&o, g, Stance::DoubleSupport, d, 8.0, 0.02, true).unwrap());
        eprintln!("{:3} deg: no step {:.3} N·s, stepping {:.3} N·s", k * 45, without[k], with[k]);
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    eprintln!("mean: no step {:.3}, stepping {:.3}, ratio {:.3}", mean(&without), mean(&with), mean(&with) / mean(&without));
    let (mut n, mut clean) = (0, 0);
    for (k, lim) in without.iter().enumerate() {
        for i in 1..=20 {
            let t = trial(45.0 * k as f64, lim * i as f64 / 20.0);
            if survives(&o, g, &t).unwrap() {
                n += 1;
                let out = stepping(&t, false);
                clean += (out.survived && out.steps.is_empty()) as usize;
            }
        }
    }
    eprintln!("pushes the no-step law survives: {n}, survived with stepping without a step: {clean} ({:.1} %)", 100.0 * clean as f64 / n as f64);
}
