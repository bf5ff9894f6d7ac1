//! No heap allocation in the controller tick and the env control step once warmed up.
//!
//! A counting global allocator wraps `System`; it counts only on a thread whose thread-local `ARMED`
//! flag is set, so the test harness's other threads (and the other tests of this binary running in
//! parallel) do not disturb the count.

use floatbase::control::{BalanceController, BalanceGains, BalanceTargets, ContactSet, ControlInputs};
use floatbase::envs::{BaseLaw, EnvConfig, NaoEnv, Randomization, ResidualMode, ScriptedPush};
use floatbase::sim::Drive;
use floatbase::model::nao::nao;
use floatbase::sim::{Sim, SimOptions};
use floatbase::tasks::BalanceTask;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static COUNT: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
}

fn note() {
    // `try_with`: the flag may be gone while a thread is being torn down.
    if ARMED.try_with(|a| a.get()).unwrap_or(false) {
        COUNT.fetch_add(1, Ordering::Relaxed);
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Heap allocations `f` makes on this thread. (`COUNT` is shared, but only armed threads add to it and
/// the tests that arm it hold `SERIAL`.)
fn allocations<R>(f: impl FnOnce() -> R) -> (usize, R) {
    let before = COUNT.load(Ordering::SeqCst);
    ARMED.with(|a| a.set(true));
    let r = f();
    ARMED.with(|a| a.set(false));
    (COUNT.load(Ordering::SeqCst) - before, r)
}

static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

#[test]
fn the_controller_tick_does_not_allocate() {
    let _guard = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let mut sim = Sim::new(nao(), SimOptions::default()).unwrap();
    sim.reset_standing().unwrap();
    let model = sim.model().clone();
    let mut task = BalanceTask::new(&model, sim.q(), Default::default()).unwrap();
    let mut ctrl = BalanceController::new(model.clone(), ContactSet::nao_feet(&model).unwrap(), sim.q(), BalanceGains::default());
    // Targets of double support (t = 1 s, the COG shift) and of one foot (t = 3 s, the lift: joint rows).
    let (_, double, double_flags) = task.targets(&model, 1.0, &ctrl.ik.q_des.clone());
    let (_, single, single_flags) = task.targets(&model, 3.0, &ctrl.ik.q_des.clone());
    assert!(!single.joints.is_empty());
    let tick = |ctrl: &mut BalanceController, sim: &mut Sim, targets: &BalanceTargets, flags: [bool; 2]| {
        let tau = &ctrl.compute(sim.q(), sim.v(), &ControlInputs::new(targets, &flags, 1e-3)).unwrap().tau;
        assert!(tau.iter().all(|x| x.is_finite()));
    };
    // Warm-up: both contact sets once, with a switch each way.
    for (targets, flags) in [(&double, double_flags), (&single, single_flags), (&double, double_flags)] {
        for _ in 0..3 {
            tick(&mut ctrl, &mut sim, targets, flags);
        }
    }
    let mut counts = Vec::new();
    for (name, targets, flags) in [("double support", &double, double_flags), ("one foot (after a switch)", &single, single_flags), ("double support (after a switch)", &double, double_flags)] {
        let (n, ()) = allocations(|| {
            for _ in 0..10 {
                tick(&mut ctrl, &mut sim, targets, flags);
            }
        });
        eprintln!("{name}: {} allocations per tick", n as f64 / 10.0);
        counts.push((name, n));
    }
    assert!(counts.iter().all(|(_, n)| *n == 0), "allocations in 10 ticks: {counts:?}");
}

/// Steps `env` from a reset with seed 1 for up to `steps` control steps after the first; returns the
/// allocations of each step after the first (until an episode end, which is excluded).
fn env_run(env: &mut NaoEnv, steps: usize, label: &str) -> Vec<usize> {
    env.reset(Some(1), None).unwrap();
    let dim = env.action_dim();
    let action = |k: usize| -> Vec<f32> { (0..dim).map(|i| 0.05 * ((0.37 * (i + 1) as f64 * k as f64).sin() as f32)).collect() };
    let actions: Vec<Vec<f32>> = (0..=steps).map(action).collect();
    env.step(&actions[0]).unwrap();
    let mut counts = Vec::new();
    for (k, a) in actions[1..].iter().enumerate() {
        let (n, out) = allocations(|| env.step(a).map(|o| (o.terminated, o.truncated)));
        let (terminated, truncated) = out.unwrap();
        counts.push(n);
        if terminated || truncated {
            eprintln!("{label}: episode ended at step {}", k + 2);
            break;
        }
    }
    counts
}

#[test]
fn the_env_control_step_does_not_allocate() {
    let _guard = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    // Torque drives: both residuals on both laws at every simulator step. Position drives: the target
    // residual on the law once a control step, or on the pose base with and without the plan's
    // feed-forward.
    let mut cases = Vec::new();
    for task in ["balance", "one_leg"] {
        for residual in [ResidualMode::Torque, ResidualMode::Cog] {
            for base in [BaseLaw::Qr, BaseLaw::Force] {
                cases.push((task, Drive::Torque, residual, base, false));
            }
        }
        for (base, feedforward) in [(BaseLaw::Qr, false), (BaseLaw::Pose, false), (BaseLaw::Pose, true)] {
            cases.push((task, Drive::Position, ResidualMode::Target, base, feedforward));
        }
    }
    let mut failures = Vec::new();
    for (task, drive, residual, base, feedforward) in cases {
        let mut config = if task == "balance" { EnvConfig::balance() } else { EnvConfig::one_leg() };
        config.drive = drive;
        config.residual = residual;
        config.base = base;
        config.pose_feedforward = feedforward;
        // A push allocates its record (`StepOutcome::pushes` names the body): none in the window.
        config.pushes.interval = (1e6, 1e6);
        let mut env = NaoEnv::new(config).unwrap();
        // One-leg: 450 control steps (4.5 s) cross pause, shift, the lift (a contact switch) and
        // reach the one-foot balance.
        let steps = if task == "balance" { 100 } else { 450 };
        let label = format!("{task} {drive:?} {residual:?} {base:?}{}", if feedforward { " feed-forward" } else { "" });
        // Warm-up: the same episode once (the first contact switch and the first contact counts
        // the simulator meets size buffers), then the measured one, after its first step. On two feet
        // the warm-up is half as long, so the measured episode's second half records its COG IK's run
        // on the tape where the first half replays it (`control::ik_tape`: memory reserved up front).
        let warm_up = if task == "balance" { steps / 2 } else { steps };
        let first = env_run(&mut env, warm_up, &label);
        let counts = env_run(&mut env, steps, &label);
        // The measured window must reach what it is meant to cover: on one leg past the lift's contact
        // switch (2.5 s: the 0.5 s pause and the 2 s shift; the bare pose ends at 4.0 s, its lifted sole
        // still loaded), on two feet all its steps.
        let needed = if task == "balance" { steps } else { 300 };
        assert!(counts.len() >= needed, "{label}: the episode ended after {} measured steps, before {needed}", counts.len());
        let total: usize = counts.iter().sum();
        let first_total: usize = first.iter().sum();
        eprintln!(
            "{label}: {:.2} allocations per control step over {} steps (warm-up episode: {:.2}, at most {} in a step)",
            total as f64 / counts.len() as f64,
            counts.len(),
            first_total as f64 / first.len() as f64,
            first.iter().max().unwrap()
        );
        if total > 0 {
            failures.push((label, counts.iter().enumerate().filter(|(_, n)| **n > 0).map(|(k, n)| (k + 2, *n)).collect::<Vec<_>>()));
        }
    }
    assert!(failures.is_empty(), "allocations after the first step (step, count): {failures:?}");
}

/// With the capture-point stepping law: its tick standing, through a step's swing and settle, and at rest
/// (the recentre, the restart) allocates nothing either. A scripted backward torso push makes the robot
/// step; the measured episode is the third run of the same seeded one (the first two size the buffers).
/// Left out are the control steps where a push starts (its record names the body) and where the one-leg
/// task starts over after a step (a new task plan is built): events, not ticks.
#[test]
fn the_stepping_env_control_step_does_not_allocate() {
    let _guard = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let mut failures = Vec::new();
    // Balance: 2.45 N·s backward at 0.5 s (the no-step law's limit backward is 2.34 N·s): a step, its settle,
    // the recentre at rest and the restart; on the position drives 2.35 N·s: a step, after which this
    // robot with these actions falls (the swing and the touchdown are measured). One-leg: 2.4 N·s backward
    // in the pause (0.2 s), where the task starts over after the step.
    for (task, push_time, impulse, drive, residual, rests) in [
        ("balance", 0.5, 2.45, Drive::Torque, ResidualMode::Torque, true),
        ("balance", 0.5, 2.45, Drive::Torque, ResidualMode::Cog, true),
        ("balance", 0.5, 2.35, Drive::Position, ResidualMode::Target, false),
        ("one_leg", 0.2, 2.4, Drive::Torque, ResidualMode::Torque, true),
    ] {
        let mut config = if task == "balance" { EnvConfig::balance() } else { EnvConfig::one_leg() };
        config.stepping = true;
        config.drive = drive;
        config.residual = residual;
        config.pushes.interval = (1e6, 1e6);
        // The nominal robot (a randomised one may fall after the push instead of standing again).
        let friction = SimOptions::default().friction;
        config.randomization = Randomization { mass: 0.0, com_offset: 0.0, friction: (friction, friction), motor_strength: (1.0, 1.0), latency: 0 };
        let label = format!("{task} stepping {drive:?} {residual:?}");
        let push = ScriptedPush { time: push_time, body: "torso".into(), impulse: [-impulse, 0.0, 0.0], duration: 0.1 };
        let mut env = NaoEnv::new(config).unwrap();
        let dim = env.action_dim();
        let steps = 700; // 7 s: the push, the step, its settle, the recentre at rest and the restart
        let actions: Vec<Vec<f32>> = (0..steps).map(|k| (0..dim).map(|i| 0.02 * ((0.37 * (i + 1) as f64 * k as f64).sin() as f32)).collect()).collect();
        let mut counts = Vec::new();
        let (mut landed, mut rested) = (false, false);
        for run in 0..3 {
            env.reset(Some(1), Some(vec![push.clone()])).unwrap();
            counts.clear();
            (landed, rested) = (false, false);
            for (k, a) in actions.iter().enumerate() {
                let restarts = env.task_plan().map(|t| t.restarts).unwrap_or(0);
                let (n, out) = allocations(|| env.step(a));
                let out = out.unwrap();
                let restarted = env.task_plan().map(|t| t.restarts).unwrap_or(0) != restarts;
                if k > 0 && out.pushes.is_empty() && !restarted {
                    counts.push((k + 1, n));
                }
                let plan = env.stepping_plan().unwrap();
                landed |= plan.law.steps.first().is_some_and(|s| s.touchdown_time.is_some());
                rested |= restarted || (landed && plan.law.steps_since_restart().is_empty());
                if out.terminated || out.truncated {
                    eprintln!("{label}: run {run} ended at step {} ({:?})", k + 1, out.failure);
                    break;
                }
            }
        }
        // The window must hold a step's swing and touchdown, and (where the robot stands again) the rest
        // after it.
        assert!(landed, "{label}: no step landed");
        assert!(rested || !rests, "{label}: no rest after the step");
        let total: usize = counts.iter().map(|(_, n)| n).sum();
        eprintln!("{label}: {total} allocations over {} control steps", counts.len());
        if total > 0 {
            failures.push((label, counts.into_iter().filter(|(_, n)| *n > 0).collect::<Vec<_>>()));
        }
    }
    assert!(failures.is_empty(), "allocations (step, count): {failures:?}");
}
