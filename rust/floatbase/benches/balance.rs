//! Criterion benchmark of the balance controller's compute time per 1 kHz tick on the NAO (COG IK, joint
//! PD, QR law with force distribution), in double and single support.

use criterion::{criterion_group, criterion_main, Criterion};
use floatbase::control::{BalanceController, BalanceGains, ContactSet, ControlInputs};
use floatbase::model::nao::nao;
use floatbase::sim::{Sim, SimOptions};
use floatbase::tasks::BalanceTask;

fn tick(c: &mut Criterion) {
    let mut sim = Sim::new(nao(), SimOptions::default()).unwrap();
    sim.reset_standing().unwrap();
    let model = sim.model().clone();
    let mut task = BalanceTask::new(&model, sim.q(), Default::default()).unwrap();
    let mut ctrl = BalanceController::new(model.clone(), ContactSet::nao_feet(&model).unwrap(), sim.q(), BalanceGains::default());
    let (q, v) = (sim.q().to_vec(), sim.v().to_vec());
    for (name, t) in [("double_support", 1.0), ("single_support", 6.0)] {
        let (_, targets, flags) = task.targets(&model, t, &ctrl.ik.q_des.clone());
        let inputs = ControlInputs::new(&targets, &flags, 1e-3);
        c.bench_function(&format!("balance_controller/{name}"), |b| b.iter(|| ctrl.compute(&q, &v, &inputs).unwrap().tau[0]));
    }
}

criterion_group!(benches, tick);
criterion_main!(benches);
