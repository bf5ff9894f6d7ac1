//! Criterion benchmarks of the NAO environment: one control step (`NaoEnv::step`: 10 simulator steps
//! with the balance controller at 1 kHz, then observation, reward and termination), and the
//! observation + reward + termination part alone (`NaoEnv::observe_and_evaluate`).

use criterion::{criterion_group, criterion_main, Criterion};
use floatbase::envs::{EnvConfig, NaoEnv};
use std::hint::black_box;

fn env(c: &mut Criterion) {
    for (name, config) in [("balance", EnvConfig::balance()), ("one_leg", EnvConfig::one_leg())] {
        let mut env = NaoEnv::new(config).unwrap();
        env.reset(Some(1), None).unwrap();
        let zero = vec![0.0f32; env.action_dim()];
        // Into the episode (the one-leg task: on one foot from 4 s).
        for _ in 0..450 {
            let out = env.step(&zero).unwrap();
            if out.terminated || out.truncated {
                env.reset(None, None).unwrap();
            }
        }
        c.bench_function(&format!("env/{name}/step"), |b| {
            b.iter(|| {
                let out = env.step(black_box(&zero)).unwrap();
                if out.terminated || out.truncated {
                    env.reset(None, None).unwrap();
                }
                out.reward
            })
        });
        c.bench_function(&format!("env/{name}/observe_reward_termination"), |b| b.iter(|| env.observe_and_evaluate().reward));
    }
}

criterion_group!(benches, env);
criterion_main!(benches);
