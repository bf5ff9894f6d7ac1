//! Does feeding the measured capture point back into the standing law's COG target raise its push
//! robustness? The lecture's law holds the COG IK's own configuration (no measured COM in it: the joint PD
//! alone answers a push). Here the standing plan sets the IK's COG target to `c0 − k (ξ − c0)` (horizontal),
//! `ξ = c + ċ/ω` measured, and the bisection of `largest_survived_impulse` runs in 8 directions, double
//! support, nominal robot (to 0.01 N·s). `cargo run --release --example dcm_probe -- SPEC...`, each SPEC a
//! comma list of `dcm=k`, `hip=h` (both hip pitches held at `q0 + h (ξ − c0)_x`, rad/m: a crude hip
//! strategy) and the controller's gains `kp=`, `kd=`, `com_gain=`, `posture_gain=` (an empty SPEC, `""`:
//! the shipped law).
use floatbase::algorithms::com_jacobian;
use floatbase::control::{BalanceController, BalanceGains, BalanceTargets};
use floatbase::model::{Data, Model};
use floatbase::sim::{Sim, SimOptions};
use floatbase::spatial::Vec3;
use floatbase::tasks::push_recovery::fallen;
use floatbase::tasks::{ClosedLoop, Phase, Plan, Residual};

struct DcmStand {
    c0: Vec3,
    k: f64,
    hip: f64,
    hips: Vec<(usize, f64)>,
    omega: f64,
    model: Model,
    data: Data,
}

impl Plan for DcmStand {
    fn plan(&mut self, _t: f64, sim: &Sim, _ctrl: &mut BalanceController, out: &mut BalanceTargets) -> (Phase, [bool; 2]) {
        com_jacobian(&self.model, &mut self.data, sim.q());
        let c = self.data.com;
        let v = nalgebra::DVector::from_column_slice(sim.v());
        let cd = &self.data.com_jacobian * v;
        let mut e = c + Vec3::new(cd[0], cd[1], cd[2]) / self.omega - self.c0;
        e.z = 0.0;
        out.com = self.c0 - e * self.k;
        out.com_vel = Vec3::zeros();
        out.joints.clear();
        if self.hip != 0.0 {
            for &(d, q0) in &self.hips {
                out.joints.push((d, q0 + self.hip * e.x, 0.0));
            }
        }
        out.frames.clear();
        (Phase::Pause, [true, true])
    }
}

fn survives(k: f64, hip: f64, gains: BalanceGains, impulse: Vec3) -> bool {
    let options = SimOptions::default();
    let mut sim = Sim::new(floatbase::model::nao::nao(), options).unwrap();
    sim.reset_standing().unwrap();
    let model = sim.model().clone();
    let mut data = Data::new(&model);
    let soles = ["l_sole", "r_sole"].map(|n| model.geometries.iter().position(|g| g.name == n));
    let torso = model.joint_id("root_joint").unwrap();
    let dt = sim.options().dt;
    let mut lp = ClosedLoop::new(&sim, gains).unwrap();
    let c0 = floatbase::algorithms::center_of_mass(&model, &mut data, sim.q());
    let omega = (options.gravity.norm() / c0.z).sqrt();
    let hips = ["LHipPitch", "RHipPitch"]
        .iter()
        .map(|n| {
            let j = &model.joints[model.joint_id(n).unwrap()];
            (j.idx_v, sim.q()[j.idx_q])
        })
        .collect();
    let mut plan = DcmStand { c0, k, hip, hips, omega, model: model.clone(), data: Data::new(&model) };
    let ticks = ((1.0 + 0.1 + 3.0) / dt).round() as usize;
    for tick in 0..ticks {
        if tick == (1.0 / dt).round() as usize {
            sim.push(torso, impulse, 0.1).unwrap();
        }
        if lp.tick(&mut sim, &mut plan, &Residual::default()).is_err() {
            return false;
        }
        if fallen(&sim, &model, &mut data, &soles) {
            return false;
        }
    }
    true
}

fn main() {
    for arg in std::env::args().skip(1) {
        let (mut k, mut hip, mut gains) = (0.0, 0.0, BalanceGains::default());
        for kv in arg.split(',').filter(|x| !x.is_empty()) {
            let (name, v) = kv.split_once('=').expect("key=value");
            let x: f64 = v.parse().expect("a number");
            match name {
                "dcm" => k = x,
                "hip" => hip = x,
                "kp" => gains.kp = x,
                "kd" => gains.kd = x,
                "com_gain" => gains.com_gain = x,
                "posture_gain" => gains.posture_gain = x,
                _ => panic!("unknown key {name}"),
            }
        }
        let b: Vec<f64> = (0..8)
            .map(|d| {
                let dir = (45.0 * d as f64).to_radians();
                let u = Vec3::new(dir.cos(), dir.sin(), 0.0);
                let (mut lo, mut hi) = (0.0, 8.0);
                while hi - lo > 0.01 {
                    let mid = 0.5 * (lo + hi);
                    if survives(k, hip, gains, u * mid) {
                        lo = mid
                    } else {
                        hi = mid
                    }
                }
                lo
            })
            .collect();
        let mean = b.iter().sum::<f64>() / 8.0;
        println!("{arg:?}: {} mean {mean:.3}", b.iter().map(|x| format!("{x:.2}")).collect::<Vec<_>>().join(" "));
    }
}
