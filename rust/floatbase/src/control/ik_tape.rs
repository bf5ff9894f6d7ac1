//! A record of the COG IK's run since the balance controller's last restart, replayed while a run repeats
//! it exactly.
//!
//! The COG IK reads no measured state: from a restart at `q0` with given gains, its desired configuration,
//! velocity and acceleration after each tick are a function of its inputs up to that tick (the targets,
//! the contact flags, the posture offset, the step `dt`). An environment restarts its controller at the
//! same standing configuration at every reset and, with a torque or a target residual, feeds it the same
//! plan in every episode, so its IK repeats itself episode after episode; it is ≈ 15 % of a training
//! tick (`examples/env_loop.rs` under callgrind). The tape keeps each tick's inputs (their bits, exactly)
//! and the IK's velocity `v_des` after it. A tick whose inputs equal the recorded tick's, in a run whose
//! every earlier tick did, takes that velocity through [`CogIk::advance`] (the end of a live step: the
//! same integration and filter), so the IK's state is bit for bit what stepping it would give; the first
//! tick that differs steps live and the tape records the run again from there.
//!
//! What the tape cannot see is checked instead: the IK's state before each tick must be the one the
//! tape left (a caller that moves the IK, e.g. the stepping law re-anchoring it, ends the replay until the
//! next restart), and its gains are part of each tick's inputs. A controller whose `model` is changed
//! after construction must clear its tape ([`IkTape::clear`]): the model is not compared.
//!
//! Copies of a controller share their recorded run (a copied env replays what its original recorded); a
//! copy that records again takes its own. Written here, not taken from a crate: this is memoisation of one
//! deterministic function with an exact key, a few lines on `Vec` and `Arc`.

use super::balance::ControlInputs;
use super::cog_ik::CogIk;
use crate::model::Model;
use std::sync::Arc;

/// The recorded run: the restart it started from, then per tick its inputs' bits and the IK's velocity.
#[derive(Debug, Default, PartialEq)]
struct Run {
    /// `q0`'s bits at the restart.
    start: Vec<u64>,
    /// Every tick's inputs, encoded, one after the other; `ends[k]` is where tick `k`'s end.
    keys: Vec<u64>,
    ends: Vec<usize>,
    /// `v_des` after each tick (`nv` a tick).
    v: Vec<f64>,
}

/// A copy keeps the reservation, so a copy that records (an env's copy whose run goes on differently, or
/// a vector env's sub-envs, copies of one) allocates no more than the original would.
impl Clone for Run {
    fn clone(&self) -> Run {
        fn keep<T: Clone>(v: &Vec<T>) -> Vec<T> {
            let mut out = Vec::with_capacity(v.capacity());
            out.extend_from_slice(v);
            out
        }
        Run { start: keep(&self.start), keys: keep(&self.keys), ends: keep(&self.ends), v: keep(&self.v) }
    }
}

/// The COG IK's recorded run and the replay's place in it (see the module's doc).
#[derive(Clone, Debug, Default)]
pub struct IkTape {
    /// Ticks recorded at most (0: the tape is off).
    capacity: usize,
    run: Arc<Run>,
    /// Ticks since the restart.
    tick: usize,
    /// Every tick since the restart was this input sequence's own run (none was moved from outside).
    valid: bool,
    /// The tick's inputs, encoded.
    key: Vec<u64>,
    /// The IK's state as the tape left it: `q_des`, `v_des`, `a_des`, and whether it had started.
    left_q: Vec<f64>,
    left_v: Vec<f64>,
    left_a: Vec<f64>,
    left_started: bool,
    /// Ticks replayed since the tape was made.
    replayed: u64,
}

/// Inputs of one tick, as many words as a typical tick of the one-leg task has (the reservation's unit).
const WORDS_PER_TICK: usize = 48;

impl IkTape {
    /// A tape that records up to `capacity` ticks of `model`'s IK (0: off), with its memory reserved, so
    /// recording and replaying allocate nothing (while a tick's inputs fit the reservation's average).
    pub fn new(model: &Model, capacity: usize) -> IkTape {
        let run = Run {
            start: Vec::with_capacity(model.nq),
            keys: Vec::with_capacity(capacity * WORDS_PER_TICK),
            ends: Vec::with_capacity(capacity),
            v: Vec::with_capacity(capacity * model.nv),
        };
        IkTape {
            capacity,
            run: Arc::new(run),
            tick: 0,
            valid: false,
            key: Vec::with_capacity(4 * WORDS_PER_TICK),
            left_q: vec![0.0; model.nq],
            left_v: vec![0.0; model.nv],
            left_a: vec![0.0; model.nv],
            left_started: false,
            replayed: 0,
        }
    }

    /// Whether the tape records and replays.
    pub fn is_on(&self) -> bool {
        self.capacity > 0
    }

    /// Ticks recorded.
    pub fn len(&self) -> usize {
        self.run.ends.len()
    }

    pub fn is_empty(&self) -> bool {
        self.run.ends.is_empty()
    }

    /// Ticks replayed (not stepped) since the tape was made.
    pub fn replayed(&self) -> u64 {
        self.replayed
    }

    /// Forgets the recorded run (the next restart records anew).
    pub fn clear(&mut self) {
        let run = Arc::make_mut(&mut self.run);
        run.start.clear();
        run.keys.clear();
        run.ends.clear();
        run.v.clear();
        self.valid = false;
    }

    /// The controller restarted its IK at `q0` (`ik` freshly reset): the replay starts at the recorded
    /// run's first tick if that run started from the same `q0`, else the tape records a new run.
    pub(crate) fn restart(&mut self, q0: &[f64], ik: &CogIk) {
        if !self.is_on() {
            return;
        }
        if !self.run.start.iter().copied().eq(q0.iter().map(|x| x.to_bits())) {
            self.clear();
            Arc::make_mut(&mut self.run).start.extend(q0.iter().map(|x| x.to_bits()));
        }
        self.tick = 0;
        self.valid = true;
        self.leave(ik);
    }

    /// Before the IK's step of a tick: encodes the tick's inputs and, if the run so far is the recorded
    /// one and this tick's inputs are the recorded tick's, advances `ik` along the recorded velocity and
    /// returns true (the step is done); else false (the caller steps the IK, then calls
    /// [`IkTape::record`]).
    pub(crate) fn replay(&mut self, model: &Model, ik: &mut CogIk, inputs: &ControlInputs, posture_gain: f64) -> bool {
        if !self.is_on() {
            return false;
        }
        if !self.valid || !self.untouched(ik) {
            self.valid = false; // (moved from outside: no replay, no record until the next restart)
            return false;
        }
        self.encode(ik, inputs, posture_gain);
        let k = self.tick;
        if k >= self.len() {
            return false;
        }
        let begin = if k == 0 { 0 } else { self.run.ends[k - 1] };
        if self.run.keys[begin..self.run.ends[k]] != self.key[..] {
            return false;
        }
        let nv = model.nv;
        ik.advance(model, &self.run.v[k * nv..(k + 1) * nv], inputs.dt);
        self.tick += 1;
        self.replayed += 1;
        self.leave(ik);
        true
    }

    /// After a live step of the IK (when [`IkTape::replay`] returned false): records the tick, replacing
    /// what the tape held from it on, while the run is this input sequence's own and within capacity.
    pub(crate) fn record(&mut self, model: &Model, ik: &CogIk) {
        if !self.is_on() || !self.valid {
            return;
        }
        let k = self.tick;
        if k < self.capacity {
            let nv = model.nv;
            // A valid run has replayed or recorded every tick before `k`, so the tape holds at least `k`.
            let run = Arc::make_mut(&mut self.run);
            let begin = if k == 0 { 0 } else { run.ends[k - 1] };
            run.keys.truncate(begin);
            run.ends.truncate(k);
            run.v.truncate(k * nv);
            run.keys.extend_from_slice(&self.key);
            run.ends.push(run.keys.len());
            run.v.extend_from_slice(ik.v_des.as_slice());
        }
        self.tick += 1;
        self.leave(ik);
    }

    /// The tick's inputs into `key`: the IK's gains, the step, the contact flags, the targets, the
    /// posture offset (every value by its bits, every list with its length).
    fn encode(&mut self, ik: &CogIk, inputs: &ControlInputs, posture_gain: f64) {
        let key = &mut self.key;
        key.clear();
        let bits = |x: &f64| x.to_bits();
        key.extend([ik.com_gain, ik.posture_gain, ik.damping, ik.accel_filter, posture_gain, inputs.dt].iter().map(bits));
        key.push(inputs.active.len() as u64);
        key.extend(inputs.active.iter().map(|&a| a as u64));
        let t = inputs.targets;
        key.extend(t.com.iter().chain(t.com_vel.iter()).map(bits));
        key.push(t.joints.len() as u64);
        for &(dof, pos, vel) in &t.joints {
            key.extend([dof as u64, pos.to_bits(), vel.to_bits()]);
        }
        key.push(t.frames.len() as u64);
        for f in &t.frames {
            key.push(f.frame as u64);
            key.extend(f.position.iter().chain(f.rotation.iter()).chain(f.velocity.iter()).chain(f.angular_velocity.iter()).map(bits));
            key.push(f.gain.to_bits());
        }
        match inputs.posture_offset {
            None => key.push(0),
            Some(o) => {
                key.push(1 + o.len() as u64);
                key.extend(o.iter().map(bits));
            }
        }
    }

    /// Whether `ik` is as the tape left it (bit for bit).
    fn untouched(&self, ik: &CogIk) -> bool {
        let same = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        ik.started() == self.left_started
            && same(&ik.q_des, &self.left_q)
            && same(ik.v_des.as_slice(), &self.left_v)
            && same(ik.a_des.as_slice(), &self.left_a)
    }

    fn leave(&mut self, ik: &CogIk) {
        self.left_q.copy_from_slice(&ik.q_des);
        self.left_v.copy_from_slice(ik.v_des.as_slice());
        self.left_a.copy_from_slice(ik.a_des.as_slice());
        self.left_started = ik.started();
    }
}

#[cfg(test)]
mod tests {
    use crate::control::{BalanceController, BalanceGains, BalanceTargets, ContactSet, ControlInputs};
    use crate::model::nao::{nao, standing_configuration};
    use crate::spatial::Vec3;

    fn pair() -> (BalanceController, BalanceController, Vec<f64>) {
        let model = nao();
        let q0 = standing_configuration(&model);
        let live = BalanceController::new(model.clone(), ContactSet::nao_feet(&model).unwrap(), &q0, BalanceGains::default());
        let mut taped = live.clone();
        taped.set_ik_tape(3000);
        (live, taped, q0)
    }

    /// One tick of a plan with a moving COG, a released right sole with a joint row from tick 300, and
    /// (when `bump` is that tick) a COG target moved 1 mm from it on.
    fn targets(k: usize, start: Vec3, bump: Option<usize>) -> (BalanceTargets, [bool; 2]) {
        let t = k as f64 * 1e-3;
        let mut com = start + Vec3::new(0.0, 0.02 * (1.0 - (3.0 * t).cos()), 0.0);
        if bump.is_some_and(|b| k >= b) {
            com.x += 1e-3;
        }
        let mut out = BalanceTargets { com, com_vel: Vec3::new(0.0, 0.06 * (3.0 * t).sin(), 0.0), ..Default::default() };
        let lifted = k >= 300;
        if lifted {
            out.joints.push((20, -0.4 - 0.1 * t, -0.1));
        }
        (out, [true, !lifted])
    }

    fn same(a: &BalanceController, b: &BalanceController) -> bool {
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        bits(&a.ik.q_des) == bits(&b.ik.q_des) && bits(a.ik.v_des.as_slice()) == bits(b.ik.v_des.as_slice())
            && bits(a.ik.a_des.as_slice()) == bits(b.ik.a_des.as_slice())
    }

    /// Runs `ticks` of the plan on both controllers from a restart; `touch` moves both IKs at that tick
    /// (as the stepping law re-anchors them).
    fn run(live: &mut BalanceController, taped: &mut BalanceController, q0: &[f64], ticks: usize, bump: Option<usize>, touch: Option<usize>) {
        live.restart(q0, BalanceGains::default());
        taped.restart(q0, BalanceGains::default());
        let start = live.ik.com(&live.model);
        for k in 0..ticks {
            if touch == Some(k) {
                for c in [&mut *live, &mut *taped] {
                    c.ik.q_des[2] += 1e-4;
                }
            }
            let (t, active) = targets(k, start, bump);
            let inputs = ControlInputs::new(&t, &active, 1e-3);
            live.kinematic_plan(&inputs).unwrap();
            taped.kinematic_plan(&inputs).unwrap();
            assert!(same(live, taped), "tick {k}: the taped IK is not the live one bit for bit");
        }
    }

    #[test]
    fn a_replayed_run_is_the_live_one_bit_for_bit_and_a_changed_input_steps_live_from_there() {
        let (mut live, mut taped, q0) = pair();
        run(&mut live, &mut taped, &q0, 1000, None, None);
        assert_eq!((taped.ik_tape().len(), taped.ik_tape().replayed()), (1000, 0), "the first run records");
        run(&mut live, &mut taped, &q0, 1200, None, None);
        assert_eq!((taped.ik_tape().len(), taped.ik_tape().replayed()), (1200, 1000), "the second replays, then records on");
        // The COG target moved from tick 600: replayed up to it, live (and recorded anew) from there.
        run(&mut live, &mut taped, &q0, 1200, Some(600), None);
        assert_eq!((taped.ik_tape().len(), taped.ik_tape().replayed()), (1200, 1600));
        // The first plan again: the tape holds the bumped run from 600 on.
        run(&mut live, &mut taped, &q0, 1200, None, None);
        assert_eq!(taped.ik_tape().replayed(), 2200);
    }

    #[test]
    fn an_ik_moved_from_outside_ends_the_replay_until_the_next_restart() {
        let (mut live, mut taped, q0) = pair();
        run(&mut live, &mut taped, &q0, 800, None, None);
        run(&mut live, &mut taped, &q0, 800, None, Some(400));
        assert_eq!(taped.ik_tape().replayed(), 400, "replayed up to the move only");
        assert_eq!(taped.ik_tape().len(), 800, "the run after the move is not recorded");
        run(&mut live, &mut taped, &q0, 800, None, None);
        assert_eq!(taped.ik_tape().replayed(), 1200);
        // Another start pose: a new run is recorded.
        let mut q1 = q0.clone();
        q1[0] += 0.01;
        run(&mut live, &mut taped, &q1, 500, None, None);
        assert_eq!((taped.ik_tape().len(), taped.ik_tape().replayed()), (500, 1200));
        // Other gains are other inputs: the same start pose and plan as the run just recorded, restarted
        // with a stiffer COG gain, is not replayed from it (a tape keyed without the gains would replay
        // the recorded velocities, and the IK would part from the live one).
        let gains = BalanceGains { com_gain: 1.5 * BalanceGains::default().com_gain, ..BalanceGains::default() };
        live.restart(&q1, gains);
        taped.restart(&q1, gains);
        let start = live.ik.com(&live.model);
        for k in 0..500 {
            let (t, active) = targets(k, start, None);
            let inputs = ControlInputs::new(&t, &active, 1e-3);
            live.kinematic_plan(&inputs).unwrap();
            taped.kinematic_plan(&inputs).unwrap();
            assert!(same(&live, &taped), "tick {k}: the other gains' IK is not the live one");
        }
        assert_eq!(taped.ik_tape().replayed(), 1200, "nothing replayed under other gains");
        // The tape recorded that run in place of the default gains' one, which is then live again.
        run(&mut live, &mut taped, &q1, 500, None, None);
        assert_eq!((taped.ik_tape().len(), taped.ik_tape().replayed()), (500, 1200));
    }
}
