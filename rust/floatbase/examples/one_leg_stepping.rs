//! `NaoOneLeg`'s analytic base with and without `stepping=True` (zero residual, torque drives).
//!
//! 1. The nominal robot, one 0.1 s torso push in a double-support phase (at 0.2 s in the pause, at 1.0,
//!    1.5 and 2.2 s in the COG shift; the lift starts at 2.5 s), 8 directions × 4 impulses: which
//!    episodes last the 10 s, with the steps taken and the task's restarts.
//! 2. The env's defaults (randomised robots, random pushes of 0.3–1.5 N·s every 2–4 s from the start),
//!    seeds 100–199, 12 s: how many episodes end early, by cause.
//!
//! `cargo run --release --example one_leg_stepping`
use floatbase::envs::{EnvConfig, NaoEnv, Randomization, ScriptedPush, SensorNoise};
use floatbase::sim::SimOptions;

fn nominal(stepping: bool) -> EnvConfig {
    let friction = SimOptions::default().friction;
    EnvConfig {
        randomization: Randomization { mass: 0.0, com_offset: 0.0, friction: (friction, friction), motor_strength: (1.0, 1.0), latency: 0 },
        noise: SensorNoise { gyro: 0.0, accelerometer: 0.0, encoder: 0.0, encoder_velocity: 0.0, fsr: 0.0 },
        residual_scale: 0.0,
        stepping,
        ..EnvConfig::one_leg()
    }
}

/// Runs to `steps` control steps or the end: the failure's name, if any.
fn run(env: &mut NaoEnv, steps: usize) -> Option<&'static str> {
    let zero = vec![0.0f32; env.action_dim()];
    for _ in 0..steps {
        let out = env.step(&zero).unwrap();
        if out.terminated {
            return Some(out.failure.map_or("?", |f| f.name()));
        }
    }
    None
}

fn main() {
    let impulses = [1.5, 2.0, 2.5, 3.0];
    println!("nominal robot, one push, survived 10 s of {} (8 directions x {:?} N·s):", 8 * impulses.len(), impulses);
    println!("push at | no step | stepping | gained | of them with a step | lost | episodes with a step | of them needless (the no-step law survives) | task restarts");
    for time in [0.2, 1.0, 1.5, 2.2] {
        let (mut off, mut on, mut gained, mut gained_stepping, mut lost, mut stepped, mut needless, mut restarts) = (0, 0, 0, 0, 0, 0, 0, 0);
        let mut restarted = Vec::new();
        let mut envs = [NaoEnv::new(nominal(false)).unwrap(), NaoEnv::new(nominal(true)).unwrap()];
        for k in 0..8 {
            let a = (45.0 * k as f64).to_radians();
            for j in impulses {
                let push = ScriptedPush { time, body: "torso".into(), impulse: [j * a.cos(), j * a.sin(), 0.0], duration: 0.1 };
                let mut survived = [false; 2];
                for (i, env) in envs.iter_mut().enumerate() {
                    env.reset(Some(0), Some(vec![push.clone()])).unwrap();
                    survived[i] = run(env, 1000).is_none();
                }
                let plan = envs[1].task_plan().unwrap();
                let took_step = !plan.stepping.as_ref().unwrap().law.steps.is_empty();
                stepped += took_step as usize;
                restarts += plan.restarts;
                if plan.restarts > 0 {
                    restarted.push(format!("{}° {j} N·s ({})", 45 * k, if survived[1] { "survived" } else { "lost" }));
                }
                gained_stepping += (survived[1] && !survived[0] && took_step) as usize;
                needless += (survived[0] && took_step) as usize;
                off += survived[0] as usize;
                on += survived[1] as usize;
                gained += (survived[1] && !survived[0]) as usize;
                lost += (survived[0] && !survived[1]) as usize;
            }
        }
        println!("{time:.1} s | {off} | {on} | {gained} | {gained_stepping} | {lost} | {stepped} | {needless} | {restarts} {restarted:?}");
    }
    println!("\ndefault randomisation and pushes, seeds 100-199, 12 s: episodes ended early, by cause");
    for stepping in [false, true] {
        let mut env = NaoEnv::new(EnvConfig { residual_scale: 0.0, stepping, ..EnvConfig::one_leg() }).unwrap();
        let mut causes: Vec<(&str, usize)> = Vec::new();
        let (mut stepped, mut restarts) = (0, 0);
        for seed in 100..200u64 {
            env.reset(Some(seed), None).unwrap();
            if let Some(cause) = run(&mut env, 1200) {
                match causes.iter_mut().find(|(c, _)| *c == cause) {
                    Some((_, n)) => *n += 1,
                    None => causes.push((cause, 1)),
                }
            }
            let plan = env.task_plan().unwrap();
            stepped += plan.stepping.as_ref().is_some_and(|s| !s.law.steps.is_empty()) as usize;
            restarts += plan.restarts;
        }
        let total: usize = causes.iter().map(|(_, n)| n).sum();
        println!("stepping={stepping}: {total} of 100 ended early {causes:?}; {stepped} episodes with a step, {restarts} restarts");
    }
}
