//! Writes the top-view log of one double-support push trial with the capture-point stepping law as CSV
//! (stdout): `cargo run --release --example stepping_log -- <direction deg> <impulse N·s>`.
//! Columns: t, com x y, capture point x y, left and right sole centres x y, contact flags, then the 8
//! footprint corners (left then right, x y each); a trailing `# step ...` line per step.
use floatbase::control::{BalanceGains, SteppingParams};
use floatbase::sim::SimOptions;
use floatbase::spatial::Vec3;
use floatbase::tasks::{run_push, PushTrial, Stance};

fn main() {
    let a: Vec<f64> = std::env::args().skip(1).map(|s| s.parse().expect("numbers: direction (deg), impulse (N·s)")).collect();
    let (deg, j) = (a.first().copied().unwrap_or(180.0), a.get(1).copied().unwrap_or(2.5));
    let d = deg.to_radians();
    let trial = PushTrial { stance: Stance::DoubleSupport, impulse: Vec3::new(d.cos(), d.sin(), 0.0) * j, duration: 0.1, horizon: 3.0 };
    let o = run_push(&SimOptions::default(), BalanceGains::default(), &trial, Some(SteppingParams::default()), true).unwrap();
    println!("t,com_x,com_y,xi_x,xi_y,l_x,l_y,r_x,r_y,l_on,r_on,{}", (0..16).map(|k| format!("fp{k}")).collect::<Vec<_>>().join(","));
    for s in &o.log {
        let fp: Vec<String> = s.footprints.iter().flat_map(|f| f.iter().flat_map(|p| [p.x, p.y])).map(|x| format!("{x:.5}")).collect();
        println!("{:.3},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{},{},{}", s.t, s.com.x, s.com.y, s.xi.x, s.xi.y, s.soles[0].x, s.soles[0].y, s.soles[1].x, s.soles[1].y, s.active[0] as u8, s.active[1] as u8, fp.join(","));
    }
    for s in &o.steps {
        let l = s.landed.map(|p| format!("{:.4} {:.4}", p.x, p.y)).unwrap_or_else(|| "none".into());
        println!("# step swing={} start={:.3} target={:.4} {:.4} landed={} xi_predicted={:.4} {:.4}", if s.swing == 0 { "left" } else { "right" }, s.start_time, s.target.x, s.target.y, l, s.xi_predicted.x, s.xi_predicted.y);
    }
    println!("# survived={} fell_at={:?} direction={deg} impulse={j}", o.survived, o.fell_at);
}
