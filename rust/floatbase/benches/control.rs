//! Criterion benchmarks of the controllers in `floatbase::control` on the built-in NAO, per 1 kHz tick.
//! `osc/*`: operational space control of the left hand (`l_gripper`), `update` (dynamics, Jacobian,
//! drift, Λ, J̄, μ, p) and `control` (PD reference and torque with a null-space torque).

use criterion::{criterion_group, criterion_main, Criterion};
use floatbase::control::osc::{OperationalSpace, TaskGains, TaskTarget, POSE, POSITION};
use floatbase::model::nao::{standing_configuration, NAO_URDF};
use floatbase::spatial::Vec3;
use floatbase::{Data, Model};
use std::hint::black_box;

fn osc(c: &mut Criterion) {
    let mut g = c.benchmark_group("osc");
    for (label, floating) in [("fixed", false), ("floating", true)] {
        let model = Model::from_urdf_str(NAO_URDF, floating).unwrap();
        let mut data = Data::new(&model);
        let q = standing_configuration(&model);
        let v: Vec<f64> = (0..model.nv).map(|k| 0.3 * ((k as f64) * 0.7).sin()).collect();
        let t_null = vec![0.1; model.nv];
        let target = TaskTarget::position(Vec3::new(0.15, 0.1, 0.1), Vec3::zeros(), Vec3::zeros());
        let gains = TaskGains::critically_damped(60.0, 30.0);
        for (task, rows) in [("position", &POSITION[..]), ("pose", &POSE[..])] {
            let mut osc = OperationalSpace::for_frame(&model, "l_gripper", rows).unwrap();
            osc.armature = vec![0.005; model.nv];
            g.bench_function(format!("{label}_{task}_update"), |b| b.iter(|| osc.update(&model, &mut data, black_box(&q), black_box(&v))));
            g.bench_function(format!("{label}_{task}_control"), |b| b.iter(|| osc.control(black_box(&target), &gains, Some(&t_null))[0]));
        }
    }
    g.finish();
}

criterion_group!(benches, osc);
criterion_main!(benches);
