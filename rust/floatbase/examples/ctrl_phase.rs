//! `examples/ctrl_loop.rs` for one phase, for instruction counts: `cargo run --release --example
//! ctrl_phase -- double|single [ticks]` prints a hash of the torques. Under `valgrind --tool=callgrind`,
//! the difference of two tick counts (e.g. 2000 and 1000) over their difference is the cost of one tick.
use floatbase::control::{BalanceController, BalanceGains, ContactSet, ControlInputs};
use floatbase::model::nao::nao;
use floatbase::sim::{Sim, SimOptions};
use floatbase::tasks::BalanceTask;

fn main() {
    let mode = std::env::args().nth(1).unwrap();
    let n: usize = std::env::args().nth(2).and_then(|s| s.parse().ok()).unwrap_or(2000);
    let mut sim = Sim::new(nao(), SimOptions::default()).unwrap();
    sim.reset_standing().unwrap();
    let model = sim.model().clone();
    let mut task = BalanceTask::new(&model, sim.q(), Default::default()).unwrap();
    let mut ctrl = BalanceController::new(model.clone(), ContactSet::nao_feet(&model).unwrap(), sim.q(), BalanceGains::default());
    let (q, v) = (sim.q().to_vec(), sim.v().to_vec());
    let mut h: u64 = 0xcbf29ce484222325;
    let t = if mode == "double" { 1.0 } else { 6.0 };
    let (_, targets, flags) = task.targets(&model, t, &ctrl.ik.q_des.clone());
    let inputs = ControlInputs::new(&targets, &flags, 1e-3);
    for _ in 0..n {
        let out = ctrl.compute(&q, &v, &inputs).unwrap();
        for x in out.tau.iter() {
            h = (h ^ x.to_bits()).wrapping_mul(0x100000001b3);
        }
    }
    println!("{mode} tau hash {h:016x}");
}
