//! Criterion benchmark of one simulator step (1 ms) of the NAO standing on both feet under a joint PD.
//! Compare with MuJoCo on the same NAO: `python -m floatbase.bench_sim` or `../shared/tools/mjnao`.

use criterion::{criterion_group, criterion_main, Criterion};
use floatbase::model::nao::{nao, standing_configuration};
use floatbase::sim::{Sim, SimOptions};

fn step(c: &mut Criterion) {
    let mut sim = Sim::new(nao(), SimOptions::default()).unwrap();
    sim.reset_standing().unwrap();
    let target = standing_configuration(&sim.model());
    let dofs: Vec<(usize, usize)> = sim.actuated_dofs().iter().map(|&k| (k, sim.model().joints[sim.model().dof_joint[k]].idx_q)).collect();
    let mut tau = vec![0.0; sim.nu()];
    for _ in 0..500 {
        sim.step(&tau).unwrap();
    }
    let start = sim.get_state();
    c.bench_function("sim/step_standing", |b| {
        b.iter(|| {
            if sim.time() > 5.0 {
                sim.set_state(&start).unwrap();
            }
            for (t, &(k, iq)) in tau.iter_mut().zip(&dofs) {
                *t = 20.0 * (target[iq] - sim.q()[iq]) - 0.3 * sim.v()[k];
            }
            sim.step(&tau).unwrap();
        })
    });
}

criterion_group!(benches, step);
criterion_main!(benches);
