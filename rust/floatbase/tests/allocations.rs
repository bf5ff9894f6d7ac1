//! No heap allocation in the controller tick and the env control step once warmed up.
//!
//! A counting global allocator wraps `System`; it counts only on a thread whose thread-local `ARMED`
//! flag is set, so the test harness's other threads (and the other tests of this binary running in
//! parallel) do not disturb the count.

use floatbase::control::{BalanceController, BalanceGains, BalanceTargets, ContactSet};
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
    let model = sim.model.clone();
    let mut task = BalanceTask::new(&model, sim.q(), Default::default()).unwrap();
    let mut ctrl = BalanceController::new(model.clone(), ContactSet::nao_feet(&model).unwrap(), sim.q(), BalanceGains::default());
    // Targets of double support (t = 1 s, the COG shift) and of one foot (t = 3 s, the lift: joint rows).
    let (_, double, double_flags) = task.targets(&model, 1.0, &ctrl.ik.q_des.clone());
    let (_, single, single_flags) = task.targets(&model, 3.0, &ctrl.ik.q_des.clone());
    assert!(!single.joints.is_empty());
    let tick = |ctrl: &mut BalanceController, sim: &mut Sim, targets: &BalanceTargets, flags: [bool; 2]| {
        ctrl.contacts.active.copy_from_slice(&flags);
        let tau = &ctrl.compute(sim.q(), sim.v(), targets, 1e-3).tau;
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
