//! How much the motors' limits cost the analytic law's push robustness: the largest 0.1 s torso push
//! survived (bisection to 0.01 N·s) in 8 directions, in double support and on one foot, with the drives'
//! torque and speed-torque limits as modelled and without them (the law unchanged).
//! `cargo run --release --example limits_probe`.
use floatbase::control::BalanceGains;
use floatbase::sim::SimOptions;
use floatbase::tasks::push_recovery::{largest_survived_impulse, Stance};

fn main() {
    for (name, stance) in [("double", Stance::DoubleSupport), ("single", Stance::SingleSupport)] {
        for limits in [true, false] {
            let mut o = SimOptions::default();
            o.actuators.torque_limits = limits;
            o.actuators.speed_torque = limits;
            let b: Vec<f64> = (0..8)
                .map(|k| largest_survived_impulse(&o, BalanceGains::default(), stance, (45.0 * k as f64).to_radians(), 8.0, 0.01).unwrap())
                .collect();
            let mean = b.iter().sum::<f64>() / 8.0;
            println!("{name} limits={limits}: {} mean {mean:.3}", b.iter().map(|x| format!("{x:.2}")).collect::<Vec<_>>().join(" "));
        }
    }
}
