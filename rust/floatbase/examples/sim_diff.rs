//! Writes the trajectory of the standing NAO under a joint PD, pushed at 0.2 s, as text (one line of q
//! and v per 10 ms), to compare two builds: `cargo run --release --example sim_diff -- <impulse N·s> <seconds> > out.txt`.
use floatbase::model::nao::{nao, standing_configuration};
use floatbase::sim::{Sim, SimOptions};
use floatbase::spatial::Vec3;

fn main() {
    let a: Vec<f64> = std::env::args().skip(1).map(|s| s.parse().unwrap()).collect();
    let (impulse, seconds) = (a.first().copied().unwrap_or(0.0), a.get(1).copied().unwrap_or(2.0));
    let mut sim = Sim::new(nao(), SimOptions::default()).unwrap();
    sim.reset_standing().unwrap();
    let target = standing_configuration(sim.model());
    let dofs: Vec<(usize, usize)> = sim.actuated_dofs().iter().map(|&k| (k, sim.model().joints[sim.model().dof_joint[k]].idx_q)).collect();
    let torso = sim.model().joints.iter().position(|j| j.name == "root_joint" || j.name == "root").unwrap_or(1);
    let mut tau = vec![0.0; sim.nu()];
    let steps = (seconds * 1000.0) as usize;
    for s in 0..steps {
        if s == 200 && impulse != 0.0 {
            sim.push(torso, Vec3::new(impulse, 0.0, 0.0), 0.1).unwrap();
        }
        for (t, &(k, iq)) in tau.iter_mut().zip(&dofs) {
            *t = 20.0 * (target[iq] - sim.q()[iq]) - 0.3 * sim.v()[k];
        }
        if sim.step(&tau).is_err() {
            break;
        }
        if s % 10 == 9 {
            let line: Vec<String> = sim.q().iter().chain(sim.v()).map(|x| format!("{x:e}")).collect();
            println!("{}", line.join(" "));
        }
    }
}
