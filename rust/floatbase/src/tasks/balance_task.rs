//! The balance task of SL's `balance_task.cpp`: shift the COG over the stance foot along a min-jerk
//! trajectory, release the other foot's constraint and lift that leg along a min-jerk joint trajectory,
//! balance on one foot, put the foot down (back to the pose it was released at, along a min-jerk line),
//! restore the constraint and shift the COG back; then the same on the other side.

use crate::control::min_jerk;
use crate::algorithms::{center_of_mass, forward_kinematics, frame_placement, update_frame_placements};
use crate::control::{BalanceTargets, FrameRow};
use crate::model::{Data, Model, ModelError};
use crate::spatial::{Vec3, SE3};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    Left,
    Right,
}

impl Side {
    pub fn index(self) -> usize {
        match self {
            Side::Left => 0,
            Side::Right => 1,
        }
    }
    pub fn other(self) -> Side {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
}

/// The phases; `side` is the stance side.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Shift(Side),
    Lift(Side),
    Balance(Side),
    PutDown(Side),
    Settle(Side),
    ShiftBack(Side),
    Pause,
    Done,
}

impl Phase {
    pub fn name(&self) -> String {
        match self {
            Phase::Shift(s) => format!("shift_{}", s.name()),
            Phase::Lift(s) => format!("lift_{}", s.other().name()),
            Phase::Balance(s) => format!("balance_on_{}", s.name()),
            Phase::PutDown(s) => format!("put_down_{}", s.other().name()),
            Phase::Settle(s) => format!("settle_{}", s.other().name()),
            Phase::ShiftBack(s) => format!("shift_back_from_{}", s.name()),
            Phase::Pause => "pause".into(),
            Phase::Done => "done".into(),
        }
    }
    /// The stance side while one foot is free (lift, balance, put down).
    pub fn single_support(&self) -> Option<Side> {
        match self {
            Phase::Lift(s) | Phase::Balance(s) | Phase::PutDown(s) => Some(*s),
            _ => None,
        }
    }
    /// A small integer for observations: 0 pause/done, then the phases in order.
    pub fn code(&self) -> u8 {
        match self {
            Phase::Pause | Phase::Done => 0,
            Phase::Shift(_) => 1,
            Phase::Lift(_) => 2,
            Phase::Balance(_) => 3,
            Phase::PutDown(_) => 4,
            Phase::Settle(_) => 5,
            Phase::ShiftBack(_) => 6,
        }
    }
}

/// Durations (s) and the leg lift.
#[derive(Clone, Debug, PartialEq)]
pub struct BalanceTaskParams {
    pub start_pause: f64,
    pub shift_time: f64,
    pub lift_time: f64,
    pub balance_time: f64,
    pub down_time: f64,
    pub settle_time: f64,
    pub back_time: f64,
    pub pause: f64,
    /// Change of hip, knee and ankle pitch of the lifted leg (rad); hip + knee + ankle = 0 keeps the sole level.
    pub lift: [f64; 3],
    /// Hip roll of the lifted leg away from the stance leg over the lift (rad, ≥ 0), the ankle roll turned
    /// back by as much so the sole stays level: it keeps a high-lifted foot clear of the stance leg (the
    /// knee's flexion brings the foot in, toward the hip above it). 0 by default (the lecture's task).
    pub lift_roll: f64,
    /// Stance sides in order.
    pub sides: Vec<Side>,
    /// COG target over the stance foot: the centre of its force-sensor polygon plus this (m, x forward).
    pub com_offset: [f64; 2],
    /// The stance-side arm is raised sideways by this (rad of shoulder roll) during the COG shift and held
    /// up on one foot: its mass moves out over the stance foot, so the stance hip's roll torque (the
    /// joint nearest its limit on one foot) falls, from 0.76 to 0.71 of the limit on the nominal NAO at
    /// the default 0.9 rad.
    pub arm_abduction: f64,
}

/// The largest [`BalanceTaskParams::lift_roll`] (rad): from the one-foot posture on the left foot, the lifted
/// right ankle's roll turns back to 0.40 rad at 0.3, its limit (the hip roll, −0.49, is within its −0.79).
pub const MAX_LIFT_ROLL: f64 = 0.3;
/// The largest [`BalanceTaskParams::arm_abduction`] (rad).
pub const MAX_ARM_ABDUCTION: f64 = 1.0;

impl Default for BalanceTaskParams {
    fn default() -> Self {
        BalanceTaskParams {
            start_pause: 0.5,
            shift_time: 2.0,
            lift_time: 1.5,
            balance_time: 10.0,
            down_time: 1.5,
            settle_time: 0.3,
            back_time: 2.0,
            pause: 0.5,
            lift: [-0.35, 0.7, -0.35],
            lift_roll: 0.0,
            sides: vec![Side::Left, Side::Right],
            com_offset: [0.0, 0.0],
            arm_abduction: 0.9,
        }
    }
}

/// The phase machine, with the joint coordinates of each leg (hip yaw-pitch, hip roll, hip pitch, knee,
/// ankle pitch, ankle roll) and the foot centres.
#[derive(Clone, Debug)]
pub struct BalanceTask {
    pub params: BalanceTaskParams,
    segments: Vec<(Phase, f64, f64)>,
    com0: Vec3,
    foot_centres: [Vec3; 2],
    legs: [[usize; 6]; 2],
    /// The lifted leg's joints when the lift began (where it is put back).
    swing_start: [f64; 6],
    swing_side: Option<Side>,
    soles: [usize; 2],
    release_pose: SE3,
    down_start: Option<SE3>,
    /// Each side's shoulder roll: its velocity index, configuration index and the sign that raises it
    /// sideways (left +, right −); and the stance arm's angle when its shift began.
    arms: [(usize, usize, f64); 2],
    arm_start: Option<(Side, f64)>,
    /// The shoulder rolls (left, right) the arm is raised from, if not from where each shift finds it: see
    /// [`BalanceTask::set_arm_rest`].
    arm_rest: Option<[f64; 2]>,
    data: Data,
}

const LEGS: [[&str; 6]; 2] = [
    ["LHipYawPitch", "LHipRoll", "LHipPitch", "LKneePitch", "LAnklePitch", "LAnkleRoll"],
    ["RHipYawPitch", "RHipRoll", "RHipPitch", "RKneePitch", "RAnklePitch", "RAnkleRoll"],
];
const FSRS: [[&str; 4]; 2] = [["LFsrFL_frame", "LFsrFR_frame", "LFsrRL_frame", "LFsrRR_frame"], ["RFsrFL_frame", "RFsrFR_frame", "RFsrRL_frame", "RFsrRR_frame"]];

impl BalanceTask {
    /// The task for the NAO standing at `q0`.
    pub fn new(model: &Model, q0: &[f64], params: BalanceTaskParams) -> Result<BalanceTask, ModelError> {
        let mut data = Data::new(model);
        let com0 = center_of_mass(model, &mut data, q0);
        forward_kinematics(model, &mut data, q0);
        update_frame_placements(model, &mut data);
        let mut foot_centres = [Vec3::zeros(); 2];
        for side in 0..2 {
            let mut c = Vec3::zeros();
            for f in FSRS[side] {
                c += data.o_m_f[model.frame_id(f)?].trans / 4.0;
            }
            foot_centres[side] = c;
        }
        let mut legs = [[0; 6]; 2];
        for side in 0..2 {
            for (k, name) in LEGS[side].iter().enumerate() {
                legs[side][k] = model.joints[model.joint_id(name)?].idx_v;
            }
        }
        let p = &params;
        let mut segments = Vec::new();
        let mut t = 0.0;
        let mut add = |phase: Phase, d: f64, t: &mut f64| {
            segments.push((phase, *t, d));
            *t += d;
        };
        add(Phase::Pause, p.start_pause, &mut t);
        for &s in &p.sides {
            add(Phase::Shift(s), p.shift_time, &mut t);
            add(Phase::Lift(s), p.lift_time, &mut t);
            add(Phase::Balance(s), p.balance_time, &mut t);
            add(Phase::PutDown(s), p.down_time, &mut t);
            add(Phase::Settle(s), p.settle_time, &mut t);
            add(Phase::ShiftBack(s), p.back_time, &mut t);
            add(Phase::Pause, p.pause, &mut t);
        }
        let soles = [model.frame_id("l_sole")?, model.frame_id("r_sole")?];
        let mut arms = [(0, 0, 1.0), (0, 0, -1.0)];
        for (side, name) in ["LShoulderRoll", "RShoulderRoll"].iter().enumerate() {
            let j = &model.joints[model.joint_id(name)?];
            arms[side].0 = j.idx_v;
            arms[side].1 = j.idx_q;
        }
        Ok(BalanceTask { params, segments, com0, foot_centres, legs, swing_start: [0.0; 6], swing_side: None, soles, release_pose: SE3::identity(), down_start: None, arms, arm_start: None, arm_rest: None, data })
    }

    /// The shoulder rolls (left, right) at `q`.
    pub fn shoulder_rolls(&self, q: &[f64]) -> [f64; 2] {
        [q[self.arms[0].1], q[self.arms[1].1]]
    }

    /// The arm's raise in each shift goes from where the shift finds it to `rest` (the shoulder rolls,
    /// left and right) plus the abduction, instead of adding the abduction to where it is: for a task
    /// started over from a pose whose arm is already part raised (after a step in a shift).
    pub fn set_arm_rest(&mut self, rest: [f64; 2]) {
        self.arm_rest = Some(rest);
    }

    pub fn duration(&self) -> f64 {
        self.segments.last().map(|(_, t, d)| t + d).unwrap_or(0.0)
    }

    /// The phase at time `t` and the time spent in it.
    pub fn phase_at(&self, t: f64) -> (Phase, f64) {
        for &(phase, start, d) in &self.segments {
            if t < start + d {
                return (phase, t - start);
            }
        }
        (Phase::Done, t - self.duration())
    }

    /// How far through its phase time `t` is, in [0, 1].
    pub fn phase_progress(&self, t: f64) -> f64 {
        for &(_, start, d) in &self.segments {
            if t < start + d {
                return if d > 0.0 { ((t - start) / d).clamp(0.0, 1.0) } else { 1.0 };
            }
        }
        1.0
    }

    /// The COG target over the stance foot.
    pub fn stance_com(&self, side: Side) -> Vec3 {
        let c = self.foot_centres[side.index()];
        Vec3::new(c.x + self.params.com_offset[0], c.y + self.params.com_offset[1], self.com0.z)
    }

    pub fn initial_com(&self) -> Vec3 {
        self.com0
    }

    /// The joint coordinates of a leg (hip yaw-pitch … ankle roll).
    pub fn leg_dofs(&self, side: Side) -> [usize; 6] {
        self.legs[side.index()]
    }

    /// Targets and contact flags (left, right) at time `t`; `q_des` is the controller's desired
    /// configuration (read when a lift begins).
    pub fn targets(&mut self, model: &Model, t: f64, q_des: &[f64]) -> (Phase, BalanceTargets, [bool; 2]) {
        let mut out = BalanceTargets::default();
        let (phase, contacts) = self.targets_into(model, t, q_des, &mut out);
        (phase, out, contacts)
    }

    /// [`BalanceTask::targets`] into `out` (its lists cleared and refilled: no allocation once they have
    /// the capacity); returns the phase and the contact flags.
    pub fn targets_into(&mut self, model: &Model, t: f64, q_des: &[f64], out: &mut BalanceTargets) -> (Phase, [bool; 2]) {
        let (phase, tp) = self.phase_at(t);
        out.com = self.com0;
        out.com_vel = Vec3::zeros();
        out.joints.clear();
        out.frames.clear();
        let mut contacts = [true, true];
        let com_move = |a: Vec3, b: Vec3, d: f64, out: &mut BalanceTargets| {
            for k in 0..2 {
                let (x, v, _) = min_jerk(a[k], b[k], d, tp);
                out.com[k] = x;
                out.com_vel[k] = v;
            }
        };
        match phase {
            Phase::Shift(s) => com_move(self.com0, self.stance_com(s), self.params.shift_time, out),
            Phase::ShiftBack(s) => com_move(self.stance_com(s), self.com0, self.params.back_time, out),
            Phase::Settle(s) => out.com = self.stance_com(s),
            Phase::Lift(s) | Phase::Balance(s) | Phase::PutDown(s) => {
                out.com = self.stance_com(s);
                let swing = s.other();
                contacts[swing.index()] = false;
                let dofs = self.legs[swing.index()];
                let sole = self.soles[swing.index()];
                if self.swing_side != Some(swing) {
                    // The lift begins: remember where the leg and its sole are.
                    for (k, &d) in dofs.iter().enumerate() {
                        self.swing_start[k] = q_des[model.joints[model.dof_joint[d]].idx_q];
                    }
                    self.release_pose = frame_placement(model, &mut self.data, q_des, sole);
                    self.swing_side = Some(swing);
                    self.down_start = None;
                }
                if let Phase::PutDown(_) = phase {
                    // Back to where the sole was released, along a min-jerk line, level.
                    let start = *self.down_start.get_or_insert_with(|| frame_placement(model, &mut self.data, q_des, sole));
                    let from = start.trans;
                    let to = self.release_pose.trans;
                    // The sole turns from where it is to its release orientation on the same min-jerk
                    // profile (about one fixed axis), so the frame row starts without a jump.
                    let turn = nalgebra::UnitQuaternion::from_matrix(&(self.release_pose.rot * start.rot.transpose())).scaled_axis();
                    let (s_turn, sv_turn, _) = min_jerk(0.0, 1.0, self.params.down_time, tp);
                    let rotation = nalgebra::Rotation3::from_scaled_axis(turn * s_turn).matrix() * start.rot;
                    let mut position = Vec3::zeros();
                    let mut velocity = Vec3::zeros();
                    for a in 0..3 {
                        let (x, v, _) = min_jerk(from[a], to[a], self.params.down_time, tp);
                        position[a] = x;
                        velocity[a] = v;
                    }
                    out.frames.push(FrameRow { frame: sole, position, rotation, velocity, angular_velocity: turn * sv_turn, gain: 20.0 });
                } else {
                    // Leg coordinates: hip yaw-pitch, hip roll, hip pitch, knee, ankle pitch, ankle roll; a hip
                    // roll away from the stance leg is positive on the left leg, negative on the right.
                    let away = if swing == Side::Left { 1.0 } else { -1.0 };
                    let roll = self.params.lift_roll;
                    let lift = |k: usize| match k {
                        1 => away * roll,
                        2..=4 => self.params.lift[k - 2],
                        5 => -away * roll,
                        _ => 0.0,
                    };
                    for (k, &d) in dofs.iter().enumerate() {
                        let (a, b) = (self.swing_start[k], self.swing_start[k] + lift(k));
                        let (x, v, _) = match phase {
                            Phase::Lift(_) => min_jerk(a, b, self.params.lift_time, tp),
                            _ => (b, 0.0, 0.0),
                        };
                        out.joints.push((d, x, v));
                    }
                }
            }
            Phase::Pause | Phase::Done => {}
        }
        // The stance-side arm: raised sideways along the COG shift, held up on one foot, lowered along the
        // shift back (a joint trajectory, like the lifted leg's).
        let arm = match phase {
            Phase::Shift(s) => Some((s, min_jerk(0.0, 1.0, self.params.shift_time, tp))),
            Phase::Lift(s) | Phase::Balance(s) | Phase::PutDown(s) | Phase::Settle(s) => Some((s, (1.0, 0.0, 0.0))),
            Phase::ShiftBack(s) => Some((s, min_jerk(1.0, 0.0, self.params.back_time, tp))),
            Phase::Pause | Phase::Done => None,
        };
        match arm {
            Some((s, (x, v, _))) if self.params.arm_abduction > 0.0 => {
                let (dof, iq, sign) = self.arms[s.index()];
                // From where the arm is when its side's shift begins (where the posture task left it).
                let q0 = match self.arm_start {
                    Some((side, q)) if side == s => q,
                    _ => {
                        self.arm_start = Some((s, q_des[iq]));
                        q_des[iq]
                    }
                };
                let a = sign * self.params.arm_abduction;
                let a = match self.arm_rest {
                    Some(rest) => rest[s.index()] + a - q0,
                    None => a,
                };
                out.joints.push((dof, q0 + a * x, a * v));
            }
            _ => self.arm_start = None,
        }
        if phase.single_support().is_none() {
            self.swing_side = None;
        }
        (phase, contacts)
    }
}
