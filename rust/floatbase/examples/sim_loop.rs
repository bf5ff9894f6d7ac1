//! Loops `Sim::step` on the standing NAO under a joint PD (as `benches/sim.rs`), for profiling and A/B
//! timing: `cargo run --release --example sim_loop -- [steps]` prints µs per step and a hash of the final
//! state (compare two builds bit for bit).
use floatbase::model::nao::{nao, standing_configuration};
use floatbase::sim::{Sim, SimOptions};

fn main() {
    let n: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(200_000);
    let mut sim = Sim::new(nao(), SimOptions::default()).unwrap();
    sim.reset_standing().unwrap();
    let target = standing_configuration(sim.model());
    let dofs: Vec<(usize, usize)> = sim.actuated_dofs().iter().map(|&k| (k, sim.model().joints[sim.model().dof_joint[k]].idx_q)).collect();
    let mut tau = vec![0.0; sim.nu()];
    for _ in 0..500 {
        sim.step(&tau).unwrap();
    }
    let start = sim.get_state();
    let t0 = std::time::Instant::now();
    for _ in 0..n {
        if sim.time() > 5.0 {
            sim.set_state(&start).unwrap();
        }
        for (t, &(k, iq)) in tau.iter_mut().zip(&dofs) {
            *t = 20.0 * (target[iq] - sim.q()[iq]) - 0.3 * sim.v()[k];
        }
        sim.step(&tau).unwrap();
    }
    let el = t0.elapsed();
    // A fingerprint of the final state (FNV-1a over the bits of q and v), to compare builds bit for bit.
    let mut h: u64 = 0xcbf29ce484222325;
    for x in sim.q().iter().chain(sim.v()) {
        h = (h ^ x.to_bits()).wrapping_mul(0x100000001b3);
    }
    println!("{:.3} us/step, contacts {}, state {h:016x}", el.as_secs_f64() * 1e6 / n as f64, sim.contacts().len());
}
