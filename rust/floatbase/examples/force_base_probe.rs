//! The force base (`base="force"`) standing with the zero action and no push on 200 default-randomised
//! robots (seeds 100-299), on two feet (10 s) and through the one-leg task (12 s): how many fall.
//! `cargo run --release --example force_base_probe -- [measured wrench weight]` (default the env's, 0.5;
//! 1: the measured wrenches alone).
use floatbase::envs::{BaseLaw, EnvConfig, NaoEnv};

fn main() {
    let weight: Option<f64> = std::env::args().nth(1).map(|s| s.parse().expect("a number"));
    for task in ["balance", "one_leg"] {
        let base = if task == "balance" { EnvConfig::balance() } else { EnvConfig::one_leg() };
        let mut config = EnvConfig { base: BaseLaw::Force, ..base };
        config.pushes.interval = (1e6, 1e6);
        let mut env = NaoEnv::new(config).unwrap();
        let zero = vec![0.0f32; env.action_dim()];
        let steps = if task == "balance" { 1000 } else { 1200 };
        let mut fell = vec![];
        for seed in 100..300u64 {
            env.reset(Some(seed), None).unwrap();
            if let Some(w) = weight {
                env.set_measured_wrench_weight(w);
            }
            for k in 0..steps {
                if env.step(&zero).unwrap().terminated {
                    fell.push((seed, k + 1));
                    break;
                }
            }
        }
        println!("{task}: {} of 200 fell (seed, control step): {:?}", fell.len(), &fell[..fell.len().min(8)]);
    }
}
