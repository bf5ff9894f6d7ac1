//! Fingerprints of the closed loops: hashes of their public outputs (the environments' observations,
//! rewards and states at every control step, the balance run's report with a sample (its `q`) at every
//! tick, the push trials' outcomes (with their logs) and two bisections), checked against the stored
//! `tests/fingerprints.txt` on every `cargo test`. A change that changes a line changes a result, so it
//! registers the env under a new version (CHANGELOG.md) and adds its lines, keeping the old version's
//! config beside them (as the v3 lift below), rather than editing a line in place. The hashes are of f64
//! bits: the same from the test profile (opt-level 2) and the release profile (fat LTO), and on CI's
//! machine as on the development one. `FP_UPDATE=1 cargo test -p floatbase --test fingerprints` rewrites
//! the file; the diff shows which lines moved.
use floatbase::control::{BalanceGains, SteppingParams};
use floatbase::envs::{BaseLaw, EnvConfig, NaoEnv, ResidualMode, ScriptedPush};
use floatbase::model::nao::nao;
use floatbase::rng::Rng;
use floatbase::sim::{Sim, SimOptions};
use floatbase::spatial::Vec3;
use floatbase::tasks::{self, BalanceReport, BalanceTaskParams, PushTrial, Side, Stance};

struct H(u64);
impl H {
    fn new() -> H { H(0xcbf29ce484222325) }
    fn u(&mut self, x: u64) { self.0 = (self.0 ^ x).wrapping_mul(0x100000001b3); }
    fn f(&mut self, xs: &[f64]) { for x in xs { self.u(x.to_bits()) } }
    fn f32(&mut self, xs: &[f32]) { for x in xs { self.u(x.to_bits() as u64) } }
    fn s(&mut self, s: &str) { for b in s.bytes() { self.u(b as u64) } }
}

fn env_episode(config: EnvConfig, seed: u64, scripted: bool) -> u64 {
    let mut env = NaoEnv::new(config).unwrap();
    let pushes = if scripted { Some(vec![ScriptedPush { time: 1.0, body: "torso".into(), impulse: [1.5, -0.5, 0.0], duration: 0.1 }]) } else { None };
    env.reset(Some(seed), pushes).unwrap();
    let mut rng = Rng::new(seed + 100);
    let mut h = H::new();
    h.f32(env.observation());
    for _ in 0..700 {
        let a: Vec<f32> = (0..env.action_dim()).map(|_| rng.range(-1.0, 1.0) as f32).collect();
        let out = env.step(&a).unwrap();
        h.f32(env.observation());
        h.f(&[out.reward, out.terms.alive, out.terms.com_margin, out.terms.upright, out.terms.effort, out.terms.residual, out.terms.fall]);
        h.u(out.terminated as u64); h.u(out.truncated as u64); h.u(out.diverged as u64);
        h.s(out.phase);
        h.s(&format!("{:?}", out.pushes));
        h.f(env.sim().q()); h.f(env.sim().v());
        if out.terminated || out.truncated {
            h.s("reset");
            env.reset(None, None).unwrap();
            h.f32(env.observation());
        }
    }
    h.0
}

fn fingerprints() -> Vec<String> {
    let mut lines = Vec::new();
    // The one-leg lines with NaoOneLeg-v3's lift (their lines before v4); v4's high lift has lines of its own.
    let one_leg_v3 = EnvConfig { lift_knee: 0.7, lift_roll: 0.0, arm_abduction: 0.9, ..EnvConfig::one_leg() };
    for (task, base_config) in [("balance", EnvConfig::balance()), ("one_leg", one_leg_v3.clone())] {
        for base in [BaseLaw::Qr, BaseLaw::Force, BaseLaw::None] {
            for residual in [ResidualMode::Torque, ResidualMode::Cog] {
                if base == BaseLaw::None && residual == ResidualMode::Cog { continue; }
                for (seed, scripted) in [(3u64, false), (11, true)] {
                    let c = EnvConfig { base, residual, ..base_config.clone() };
                    let a = env_episode(c, seed, scripted);
                    lines.push(format!("env {task} {base:?} {residual:?} seed {seed} scripted {scripted}: {a:016x}"));
                }
            }
        }
        // Position drives (lines of their own: the torque-drive lines stay as they were).
        for (base, residual) in [(BaseLaw::Qr, ResidualMode::Target), (BaseLaw::Qr, ResidualMode::Cog), (BaseLaw::Pose, ResidualMode::Target)] {
            let c = EnvConfig { base, residual, drive: floatbase::sim::Drive::Position, ..base_config.clone() };
            let a = env_episode(c, 3, false);
            lines.push(format!("env {task} position {base:?} {residual:?} seed 3: {a:016x}"));
        }
    }
    // NaoBalance with the stepping base, random pushes large enough to step (lines of their own).
    for drive in [floatbase::sim::Drive::Torque, floatbase::sim::Drive::Position] {
        let mut c = EnvConfig { stepping: true, drive, ..EnvConfig::balance() };
        if drive == floatbase::sim::Drive::Position {
            c.residual = ResidualMode::Target;
        }
        c.pushes.impulse = (2.5, 3.5);
        c.pushes.interval = (0.5, 1.0);
        let a = env_episode(c.clone(), 4, false);
        lines.push(format!("env balance stepping {drive:?} seed 4: {a:016x}"));
        // As NaoBalance-v2 (the observed COG target the first, no recentre at rest): its lines before v3.
        let a = env_episode(EnvConfig { observe_step_target: false, step_recentre: false, ..c }, 4, false);
        lines.push(format!("env balance stepping v2 {drive:?} seed 4: {a:016x}"));
    }
    // NaoOneLeg-v4's lift: the law and the residuals on the torque drives, the target residual and the pose
    // base on the position drives.
    for (base, residual, drive) in [
        (BaseLaw::Qr, ResidualMode::Torque, floatbase::sim::Drive::Torque),
        (BaseLaw::Qr, ResidualMode::Cog, floatbase::sim::Drive::Torque),
        (BaseLaw::Qr, ResidualMode::Target, floatbase::sim::Drive::Position),
        (BaseLaw::Pose, ResidualMode::Target, floatbase::sim::Drive::Position),
    ] {
        let a = env_episode(EnvConfig { base, residual, drive, ..EnvConfig::one_leg() }, 3, false);
        lines.push(format!("env one_leg v4 {drive:?} {base:?} {residual:?} seed 3: {a:016x}"));
    }
    // NaoOneLeg with the stepping base, pushed hard in its pause and shift (v3's lift).
    let mut c = EnvConfig { stepping: true, ..one_leg_v3 };
    c.pushes.impulse = (2.0, 3.0);
    c.pushes.interval = (0.3, 0.6);
    let a = env_episode(c.clone(), 4, false);
    lines.push(format!("env one_leg stepping seed 4: {a:016x}"));
    let a = env_episode(EnvConfig { step_recentre: false, ..c }, 4, false);
    lines.push(format!("env one_leg stepping no-recentre seed 4: {a:016x}"));
    // Balance task run (both sides, and the left only).
    for sides in [vec![Side::Left, Side::Right], vec![Side::Left]] {
        let mut sim = Sim::new(nao(), SimOptions::default()).unwrap();
        sim.reset_standing().unwrap();
        let r = tasks::run_balance_task(&mut sim, BalanceTaskParams { sides: sides.clone(), ..Default::default() }, BalanceGains::default(), 1).unwrap();
        let mut h = H::new();
        h.s(&format!("{:?}", BalanceReport { samples: vec![], ..r.clone() }));
        for x in &r.samples {
            h.f(&[x.time, x.com_margin]);
            h.f(x.com.as_slice());
            h.f(&x.sole_force);
            h.f(&x.tau);
            h.f(&x.q);
            h.s(&format!("{:?}", x.support));
        }
        lines.push(format!("balance_run {sides:?}: {:016x} completed {} samples {}", h.0, r.completed, r.samples.len()));
    }
    // Push trials.
    let o = SimOptions::default();
    let g = BalanceGains::default();
    for (stance, j, deg) in [(Stance::DoubleSupport, 1.0, 0.0), (Stance::DoubleSupport, 3.5, 180.0), (Stance::SingleSupport, 0.6, 90.0), (Stance::SingleSupport, 3.0, 0.0)] {
        let d: f64 = f64::to_radians(deg);
        let trial = PushTrial { stance, impulse: Vec3::new(d.cos(), d.sin(), 0.0) * j, duration: 0.1, horizon: 3.0 };
        let s = tasks::survives(&o, g, &trial).unwrap();
        lines.push(format!("survives {stance:?} {j} {deg}: {s}"));
    }
    for (j, deg) in [(1.0, 0.0), (2.5, 180.0), (3.2, 90.0)] {
        let d: f64 = f64::to_radians(deg);
        let trial = PushTrial { stance: Stance::DoubleSupport, impulse: Vec3::new(d.cos(), d.sin(), 0.0) * j, duration: 0.1, horizon: 3.0 };
        for stepping in [None, Some(SteppingParams::default())] {
            let out = tasks::run_push(&o, g, &trial, stepping, true).unwrap();
            let mut h = H::new();
            h.s(&format!("{out:?}"));
            lines.push(format!("run_push {j} {deg} stepping {}: {:016x} survived {} steps {}", stepping.is_some(), h.0, out.survived, out.steps.len()));
        }
        // Without the recentre at rest (as before it).
        let out = tasks::run_push(&o, g, &trial, Some(SteppingParams { recentre: false, ..Default::default() }), true).unwrap();
        let mut h = H::new();
        h.s(&format!("{out:?}"));
        lines.push(format!("run_push {j} {deg} stepping no-recentre: {:016x} survived {} steps {}", h.0, out.survived, out.steps.len()));
    }
    let best = tasks::largest_survived_impulse_with(&o, g, Stance::DoubleSupport, 2.0, 4.0, 0.1, true).unwrap();
    lines.push(format!("largest_survived_impulse_with stepping 2 rad: {best}"));
    let best = tasks::largest_survived_impulse(&o, g, Stance::SingleSupport, 1.0, 4.0, 0.1).unwrap();
    lines.push(format!("largest_survived_impulse single 1 rad: {best}"));
    lines
}

#[test]
fn the_closed_loops_reproduce_their_stored_fingerprints() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fingerprints.txt");
    let now = fingerprints();
    if std::env::var_os("FP_UPDATE").is_some() {
        std::fs::write(&path, now.join("\n") + "\n").unwrap();
        return;
    }
    let stored = std::fs::read_to_string(&path).unwrap();
    let stored: Vec<&str> = stored.lines().collect();
    let moved: Vec<String> = now
        .iter()
        .zip(&stored)
        .filter(|(a, b)| a.as_str() != **b)
        .map(|(a, b)| format!("  stored {b}\n  now    {a}"))
        .collect();
    assert!(
        moved.is_empty() && now.len() == stored.len(),
        "{} of {} fingerprints moved ({} lines now, {} stored):\n{}",
        moved.len(),
        stored.len(),
        now.len(),
        stored.len(),
        moved.join("\n")
    );
}
