//! Steps `NaoEnv` as training does, for profiling and A/B timing: `cargo run --release --example env_loop --
//! [control steps] [balance|one_leg] [torque|cog] [stepping]` runs the env of that task with the residual on the law's
//! torques or COG reference (`residual_scale` 0.3, random pushes as the shipped torque configs draw them, the
//! default randomisation and noise), uniform random actions in [−1, 1] (seeded), resetting when an episode
//! ends; prints µs per control step, the episodes run and a hash of the observations. Under `valgrind
//! --tool=callgrind`, the difference of two step counts over their difference is one control step's cost.
use floatbase::envs::{EnvConfig, NaoEnv, PushConfig, ResidualMode};
use floatbase::rng::Rng;

fn main() {
    let n: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(5_000);
    let task = std::env::args().nth(2).unwrap_or_else(|| "one_leg".into());
    let residual = std::env::args().nth(3).unwrap_or_else(|| "torque".into());
    let (base, impulse) = match task.as_str() {
        "balance" => (EnvConfig::balance(), (1.5, 4.5)),
        "one_leg" => (EnvConfig::one_leg(), (0.8, 3.0)),
        t => panic!("task must be balance or one_leg, got {t}"),
    };
    let residual = match residual.as_str() {
        "torque" => ResidualMode::Torque,
        "cog" => ResidualMode::Cog,
        r => panic!("residual must be torque or cog, got {r}"),
    };
    let pushes = PushConfig { impulse, interval: (1.5, 3.0), ..base.pushes.clone() };
    // `stepping`: with the capture-point stepping law (as the stepping residuals train).
    let stepping = std::env::args().nth(4).is_some_and(|s| s == "stepping");
    let config = EnvConfig { residual, residual_scale: 0.3, pushes, stepping, ..base };
    let mut env = NaoEnv::new(config).unwrap();
    env.reset(Some(0), None).unwrap();
    let mut rng = Rng::new(1);
    let mut action = vec![0.0f32; env.action_dim()];
    let (mut h, mut episodes): (u64, usize) = (0xcbf29ce484222325, 1);
    let t0 = std::time::Instant::now();
    for _ in 0..n {
        for a in action.iter_mut() {
            *a = rng.range(-1.0, 1.0) as f32;
        }
        let out = env.step(&action).unwrap();
        for x in env.observation() {
            h = (h ^ x.to_bits() as u64).wrapping_mul(0x100000001b3);
        }
        if out.terminated || out.truncated {
            env.reset(None, None).unwrap();
            episodes += 1;
        }
    }
    let us = t0.elapsed().as_secs_f64() * 1e6 / n as f64;
    println!("{us:.1} us/control step ({:.1} us/tick), {episodes} episodes, observation hash {h:016x}", us / env.config.substeps() as f64);
}
