//! Loops the balance controller's tick on the standing NAO (as `benches/balance.rs`), for profiling and
//! A/B timing: `cargo run --release --example ctrl_loop -- [ticks] [double|single]` prints µs per tick in
//! double and single support (or the one phase named) and a hash of the torques. For instruction counts,
//! under `valgrind --tool=callgrind` with one phase, the difference of two tick counts (e.g. 2000 and 1000)
//! over their difference is the cost of one tick.
use floatbase::control::{BalanceController, BalanceGains, ContactSet, ControlInputs};
use floatbase::model::nao::nao;
use floatbase::sim::{Sim, SimOptions};
use floatbase::tasks::BalanceTask;

fn main() {
    let n: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(50_000);
    let only = std::env::args().nth(2);
    let mut sim = Sim::new(nao(), SimOptions::default()).unwrap();
    sim.reset_standing().unwrap();
    let model = sim.model().clone();
    let mut task = BalanceTask::new(&model, sim.q(), Default::default()).unwrap();
    let mut ctrl = BalanceController::new(model.clone(), ContactSet::nao_feet(&model).unwrap(), sim.q(), BalanceGains::default());
    let (q, v) = (sim.q().to_vec(), sim.v().to_vec());
    let mut line = String::new();
    let mut h: u64 = 0xcbf29ce484222325;
    for (name, t) in [("double", 1.0), ("single", 6.0)] {
        if only.as_deref().is_some_and(|o| o != name) {
            continue;
        }
        let (_, targets, flags) = task.targets(&model, t, &ctrl.ik.q_des.clone());
        let inputs = ControlInputs::new(&targets, &flags, 1e-3);
        for _ in 0..200 {
            ctrl.compute(&q, &v, &inputs).unwrap();
        }
        let t0 = std::time::Instant::now();
        for _ in 0..n {
            let out = ctrl.compute(&q, &v, &inputs).unwrap();
            for x in out.tau.iter() {
                h = (h ^ x.to_bits()).wrapping_mul(0x100000001b3);
            }
        }
        line += &format!("{name} {:.3} ", t0.elapsed().as_secs_f64() * 1e6 / n as f64);
    }
    println!("{line}us/tick, tau hash {h:016x}");
}
