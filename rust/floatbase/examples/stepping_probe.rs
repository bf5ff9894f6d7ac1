//! Experiments on the stepping law: `cargo run --release --example stepping_probe -- [k=v,...] deg:J ...`
//! (parameter overrides of `SteppingParams`, then trials); or `bisect deg...` after the overrides for the
//! largest survived impulse per direction (tolerance 0.02 N·s); `slips` for the landing slip over the trials
//! that step and survive. Prints one line per trial.
use floatbase::control::{BalanceGains, SteppingParams};
use floatbase::sim::SimOptions;
use floatbase::spatial::Vec3;
use floatbase::tasks::{run_push, PushTrial, Stance};

fn params(s: &str) -> SteppingParams {
    let mut p = SteppingParams::default();
    for kv in s.split(',').filter(|x| !x.is_empty()) {
        let (k, v) = kv.split_once('=').expect("k=v");
        let x: f64 = v.parse().unwrap();
        match k {
            "trigger_margin" => p.trigger_margin = x,
            "cop_margin" => p.cop_margin = x,
            "landing_margin" => p.landing_margin = x,
            "swing_time" => p.swing_time = x,
            "lift_height" => p.lift_height = x,
            "min_separation" => p.min_separation = x,
            "max_forward" => p.max_forward = x,
            "max_backward" => p.max_backward = x,
            "max_lateral" => p.max_lateral = x,
            "settle_time" => p.settle_time = x,
            "min_double_support" => p.min_double_support = x,
            "max_steps" => p.max_steps = x as usize,
            "touchdown_force" => p.touchdown_force = x,
            "swing_gain" => p.swing_gain = x,
            "anchor_base" => p.anchor_base = x != 0.0,
            "replan" => p.replan = x,
            "settle_blend" => p.settle_blend = x,
            "settle_gain_scale" => p.settle_gain_scale = x,
            "rock_tilt" => p.rock_tilt = x,
            "rock_gain_scale" => p.rock_gain_scale = x,
            "rock_hold" => p.rock_hold = x,
            "unloaded_tilt" => p.unloaded_tilt = x,
            "unloaded_force" => p.unloaded_force = x,
            "trunk_relative_swing" => p.trunk_relative_swing = x != 0.0,
            "touchdown_after" => p.touchdown_after = x,
            "cop_torque_fraction" => p.cop_torque_fraction = x,
            "alternate" => p.alternate = x != 0.0,
            "anchor_level" => p.anchor_level = x,
            "recentre" => p.recentre = x != 0.0,
            "soften_heel_corners" => p.soften_heel_corners = x != 0.0,
            _ => panic!("unknown parameter {k}"),
        }
    }
    p
}

fn trial(deg: f64, j: f64) -> PushTrial {
    let d = deg.to_radians();
    PushTrial { stance: Stance::DoubleSupport, impulse: Vec3::new(d.cos(), d.sin(), 0.0) * j, duration: 0.1, horizon: 3.0 }
}

fn opts() -> SimOptions {
    let mut o = SimOptions::default();
    if std::env::var("FB_NOLIMITS").is_ok() {
        o.actuators.torque_limits = false;
        o.actuators.speed_torque = false;
    }
    o
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (p, rest) = if args.first().map(|a| a.contains('=')).unwrap_or(false) { (params(&args[0]), &args[1..]) } else { (SteppingParams::default(), &args[..]) };
    let run = |deg: f64, j: f64| run_push(&opts(), BalanceGains::default(), &trial(deg, j), Some(p), false).unwrap();
    let runlog = |deg: f64, j: f64| run_push(&opts(), BalanceGains::default(), &trial(deg, j), Some(p), true).unwrap();
    if rest.first().map(|s| s == "log").unwrap_or(false) {
        let (d, j) = rest[1].split_once(':').unwrap();
        let o = run_push(&opts(), BalanceGains::default(), &trial(d.parse().unwrap(), j.parse().unwrap()), Some(p), true).unwrap();
        println!("t     com_x  com_y  xi_x   xi_y   lx     ly     rx     ry    on  tiltL tiltR  fzL   fzR   zL     zR");
        for s in o.log.iter().filter(|s| s.t >= 0.99 && s.t <= 3.2) {
            println!("{:.2} {:6.3} {:6.3} {:6.3} {:6.3} {:6.3} {:6.3} {:6.3} {:6.3} {}{} {:5.2} {:5.2} {:5.1} {:5.1} {:6.3} {:6.3}", s.t, s.com.x, s.com.y, s.xi.x, s.xi.y, s.soles[0].x, s.soles[0].y, s.soles[1].x, s.soles[1].y, s.active[0] as u8, s.active[1] as u8, s.sole_tilt[0], s.sole_tilt[1], s.sole_fz[0], s.sole_fz[1], s.sole_z[0], s.sole_z[1]);
        }
        println!("survived={} fell={:?} steps={:?}", o.survived, o.fell_at, o.steps);
        return;
    }
    if rest.first().map(|s| s == "needless").unwrap_or(false) {
        // The sweep's needless-step count, with the no-step limits of the sweep (8 directions, 20 each).
        let lims = [2.953, 2.938, 2.609, 3.219, 2.344, 3.219, 2.609, 2.938];
        let (mut n, mut clean) = (0, 0);
        for (k, lim) in lims.iter().enumerate() {
            for i in 1..=20 {
                let t = trial(45.0 * k as f64, lim * i as f64 / 20.0);
                if floatbase::tasks::survives(&opts(), BalanceGains::default(), &t).unwrap() {
                    n += 1;
                    let o = run_push(&opts(), BalanceGains::default(), &t, Some(p), false).unwrap();
                    clean += (o.survived && o.steps.is_empty()) as usize;
                }
            }
        }
        println!("survivable {n}, without a step {clean} ({:.1} %)", 100.0 * clean as f64 / n as f64);
        return;
    }
    if rest.first().map(|s| s == "grid").unwrap_or(false) {
        // Survival over 1.0..1.5 times the no-step limits (9 impulses per direction).
        let mut total = 0;
        let mut line = String::new();
        for (deg, lim) in [(0.0, 2.95), (45.0, 2.94), (90.0, 2.61), (135.0, 3.22), (180.0, 2.34)] {
            line.push_str(&format!(" {deg}:"));
            for i in 0..9 {
                let ok = run(deg, lim * (1.0 + 0.0625 * i as f64)).survived;
                total += ok as usize * if deg == 0.0 || deg == 180.0 { 1 } else { 2 };
                line.push(if ok { '#' } else { '.' });
            }
        }
        println!("{total:3}/72 {line}");
        return;
    }
    if rest.first().map(|s| s == "slips").unwrap_or(false) {
        // The landing slip over the trials that step and survive: per direction, impulses from 0.3 N·s below
        // the no-step limit to the default stepping law's limit (the sweep's), every 0.03 N·s.
        let limits = [(0.0, 2.95, 3.03), (45.0, 2.94, 3.25), (90.0, 2.61, 2.69), (135.0, 3.22, 3.22), (180.0, 2.34, 2.53), (225.0, 3.22, 3.22), (270.0, 2.61, 2.61), (315.0, 2.94, 3.25)];
        let (mut trials, mut slips, mut resting) = (0, vec![], 0);
        for (deg, lo, hi) in limits {
            let mut j = lo - 0.3;
            while j <= hi + 1e-9 {
                let o = run(deg, j);
                trials += 1;
                if o.survived && !o.steps.is_empty() {
                    slips.push(o.landing_slip);
                    resting += o.speed_2s_after.is_some_and(|v| v < 0.01) as usize;
                }
                j += 0.03;
            }
        }
        slips.sort_by(f64::total_cmp);
        let n = slips.len();
        println!(
            "{trials} trials, {n} stepped and survived: landing slip median {:.2} mm, largest {:.2} mm, within 1 mm {}; at rest 2 s after the last touchdown (< 1 cm/s) {resting}",
            1e3 * slips[n / 2],
            1e3 * slips[n - 1],
            slips.iter().filter(|x| **x <= 1e-3).count()
        );
        return;
    }
    if rest.first().map(|s| s == "bisect").unwrap_or(false) {
        let mut all = vec![];
        for d in &rest[1..] {
            let deg: f64 = d.parse().unwrap();
            let (mut lo, mut hi) = (0.0, 8.0);
            if !run(deg, hi).survived {
                while hi - lo > 0.02 {
                    let mid = 0.5 * (lo + hi);
                    if run(deg, mid).survived { lo = mid } else { hi = mid }
                }
            } else {
                lo = hi;
            }
            println!("{deg} deg: {lo:.3}");
            all.push(lo);
        }
        println!("mean {:.3}", all.iter().sum::<f64>() / all.len() as f64);
        return;
    }
    for a in rest {
        let (d, j) = a.split_once(':').expect("deg:J");
        let (deg, j): (f64, f64) = (d.parse().unwrap(), j.parse().unwrap());
        let o = runlog(deg, j);
        let first = o.steps.first().map(|s| s.start_time).unwrap_or(f64::INFINITY);
        let pre: Vec<_> = o.log.iter().filter(|s| s.t < first).collect();
        let maxtilt = pre.iter().map(|s| s.sole_tilt[0].max(s.sole_tilt[1])).fold(0.0, f64::max);
        let tcross = pre.iter().find(|s| s.sole_tilt[0].max(s.sole_tilt[1]) > 0.05).map(|s| s.t);
        print!("pre-step max tilt {maxtilt:.3} tilt>0.05 at {tcross:?} ");
        print!("{deg}:{j} survived={} fell={:?} steps={} slip={:.4} v2={:?} overlap={} xiout={:.3}", o.survived, o.fell_at.map(|t| (t * 1000.0).round() / 1000.0), o.steps.len(), o.landing_slip, o.speed_2s_after.map(|v| (v * 1e4).round() / 1e4), o.feet_overlapped, o.max_xi_outside);
        for s in &o.steps {
            print!(" | {} t={:.3} td={:?} tgt=({:.3},{:.3}) land={:?} tilt={:?} cl={}", if s.swing == 0 { "L" } else { "R" }, s.start_time, s.touchdown_time.map(|t| (t * 1000.0).round() / 1000.0), s.target.x, s.target.y, s.landed.map(|l| ((l.x * 1000.0).round() / 1000.0, (l.y * 1000.0).round() / 1000.0)), s.landed_tilt.map(|x| (x * 1000.0).round() / 1000.0), s.clamped);
        }
        println!();
    }
}
