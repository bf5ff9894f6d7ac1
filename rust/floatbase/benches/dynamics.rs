//! Criterion benchmarks of every dynamics kernel on the built-in NAO (nq = 33, nv = 32), at a random
//! state. Compare with Pinocchio's C++ on the same model: `../shared/tools/pinbench`.

use criterion::{criterion_group, criterion_main, Criterion};
use floatbase::algorithms::{self as alg, ReferenceFrame};
use floatbase::model::nao::nao;
use floatbase::Data;
use std::hint::black_box;

/// SplitMix64 numbers in [-1, 1): a fixed, reproducible state.
fn numbers(seed: u64, n: usize) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        })
        .collect()
}

fn kernels(c: &mut Criterion) {
    let model = nao();
    let mut data = Data::new(&model);
    let mut q = model.neutral();
    let r = numbers(1, model.nq);
    for k in 7..model.nq {
        q[k] = 0.5 * r[k];
    }
    let v = numbers(2, model.nv);
    let a = numbers(3, model.nv);
    let tau = numbers(4, model.nv);
    let sole = model.frame_id("l_sole").unwrap();
    let mut g = c.benchmark_group("nao");
    g.bench_function("rnea", |b| b.iter(|| alg::rnea(&model, &mut data, black_box(&q), black_box(&v), black_box(&a))));
    g.bench_function("nle", |b| b.iter(|| alg::nonlinear_effects(&model, &mut data, black_box(&q), black_box(&v))));
    g.bench_function("crba", |b| b.iter(|| alg::crba(&model, &mut data, black_box(&q))));
    g.bench_function("aba", |b| b.iter(|| alg::aba(&model, &mut data, black_box(&q), black_box(&v), black_box(&tau))));
    g.bench_function("fk", |b| b.iter(|| alg::forward_kinematics(&model, &mut data, black_box(&q))));
    g.bench_function("joint_jacobians", |b| b.iter(|| alg::compute_joint_jacobians(&model, &mut data, black_box(&q))));
    g.bench_function("com_jacobian", |b| b.iter(|| alg::com_jacobian(&model, &mut data, black_box(&q))));
    g.bench_function("frame_jacobian_l_sole", |b| {
        b.iter(|| alg::frame_jacobian(&model, &mut data, black_box(&q), sole, ReferenceFrame::LocalWorldAligned))
    });
    g.bench_function("frame_drift_l_sole", |b| {
        b.iter(|| alg::frame_jacobian_drift(&model, &mut data, black_box(&q), black_box(&v), sole, ReferenceFrame::LocalWorldAligned))
    });
    g.finish();
}

criterion_group!(benches, kernels);
criterion_main!(benches);
