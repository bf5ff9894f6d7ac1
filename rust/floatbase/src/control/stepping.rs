//! Capture-point stepping for large pushes in double support (Pratt et al. 2006; Stephens & Atkeson 2010),
//! on top of the balance controller (COG IK → joint PD → QR law):
//!
//! - the instantaneous capture point of the linear inverted pendulum, `ξ = c + ċ / ω`, `ω = √(g / z_c)`;
//! - a step is triggered when the measured `ξ` leaves the support polygon (the convex hull of the soles)
//!   by more than `trigger_margin` (what the ankle/hip strategy recovers);
//! - the swing foot is the one on the side `ξ` left toward (no crossing steps); the stance foot's centre
//!   of pressure `p` is assumed at the point of its sole (shrunk by `cop_margin`) nearest to `ξ`, and the
//!   landing point puts the predicted touchdown capture point `ξ(T) = p + (ξ₀ − p) e^{ωT}` inside the new
//!   polygon (the sole centre `landing_margin` beyond it), clamped to the leg's reach and to a minimum
//!   lateral separation of the sole centres;
//! - the swing sole follows a min-jerk line with a lift bump (level sole) through a COG-IK frame row, while
//!   the COG reference is the LIP's motion about `p`; the IK is re-anchored at the measured configuration
//!   when a step starts and at touchdown;
//! - touchdown (the swing sole loaded late in the swing, or the trajectory's end) switches its contact on;
//!   the COG reference then moves from the measured COG and velocity to the new polygon's centre along a
//!   quintic, and another step is taken if `ξ` is still outside.

use super::cog_ik::FrameRow;
use super::{BalanceController, BalanceTargets};
use crate::algorithms::{com_jacobian, forward_kinematics};
use crate::model::Shape;
use crate::model::{Data, Model, ModelError};
use crate::spatial::polygon::{nearest_point, signed_distance, SmallPolygon};
use crate::spatial::{tilt, Mat3, Vec3, SE3};
use nalgebra::Vector2;

pub type Vec2 = Vector2<f64>;

/// The instantaneous capture point `c + ċ / ω` (horizontal).
pub fn capture_point(com: &Vec3, com_vel: &Vec3, omega: f64) -> Vec2 {
    Vec2::new(com.x + com_vel.x / omega, com.y + com_vel.y / omega)
}

/// The LIP capture point at time `t` with the centre of pressure fixed at `p`: `p + (ξ₀ − p) e^{ωt}`.
pub fn predicted_capture_point(xi0: &Vec2, p: &Vec2, omega: f64, t: f64) -> Vec2 {
    p + (xi0 - p) * (omega * t).exp()
}

/// The LIP's COG position and velocity at time `t` about a fixed centre of pressure `p`, from `c₀, ċ₀`.
pub fn lip_com(c0: &Vec2, cd0: &Vec2, p: &Vec2, omega: f64, t: f64) -> (Vec2, Vec2) {
    let x0 = c0 - p;
    let a = (x0 + cd0 / omega) * 0.5;
    let b = (x0 - cd0 / omega) * 0.5;
    let (ep, em) = ((omega * t).exp(), (-omega * t).exp());
    (p + a * ep + b * em, (a * ep - b * em) * omega)
}

/// A quintic from position `x0`, velocity `v0` (zero acceleration) to rest at `x1` in `duration`:
/// position, velocity at `t`.
pub fn quintic_to_rest(x0: f64, v0: f64, x1: f64, duration: f64, t: f64) -> (f64, f64) {
    if duration <= 0.0 || t >= duration {
        return (x1, 0.0);
    }
    let t = t.max(0.0);
    let (d, tt) = (x1 - x0, duration);
    // x(t) = x0 + v0 t + a3 t³ + a4 t⁴ + a5 t⁵ with x(T) = x1, ẋ(T) = ẍ(T) = 0.
    let a3 = (20.0 * d - 12.0 * v0 * tt) / (2.0 * tt.powi(3));
    let a4 = (-30.0 * d + 16.0 * v0 * tt) / (2.0 * tt.powi(4));
    let a5 = (12.0 * d - 6.0 * v0 * tt) / (2.0 * tt.powi(5));
    let x = x0 + v0 * t + a3 * t.powi(3) + a4 * t.powi(4) + a5 * t.powi(5);
    let v = v0 + 3.0 * a3 * t * t + 4.0 * a4 * t.powi(3) + 5.0 * a5 * t.powi(4);
    (x, v)
}

/// The yaw-only part of a rotation (a level sole with the same heading).
pub fn level(rot: &Mat3) -> Mat3 {
    let yaw = rot[(1, 0)].atan2(rot[(0, 0)]);
    let (s, c) = yaw.sin_cos();
    Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// `q` with the free-flyer's tilt from upright scaled by `1 − f` (its heading and the joints kept).
pub fn leveled(q: &[f64], f: f64) -> Vec<f64> {
    use nalgebra::{Quaternion, UnitQuaternion};
    let mut out = q.to_vec();
    if f <= 0.0 || q.len() < 7 {
        return out;
    }
    let uq = UnitQuaternion::from_quaternion(Quaternion::new(q[6], q[3], q[4], q[5]));
    let r = uq.to_rotation_matrix();
    let yaw = r[(1, 0)].atan2(r[(0, 0)]);
    let qy = UnitQuaternion::from_axis_angle(&Vec3::z_axis(), yaw);
    let tilt = qy.inverse() * uq;
    let kept = tilt.powf(1.0 - f.min(1.0));
    let qn = qy * kept;
    out[3] = qn.i;
    out[4] = qn.j;
    out[5] = qn.k;
    out[6] = qn.w;
    out
}

/// Step records reserved when a law is made (more allocate as the steps are taken).
const STEP_RECORDS: usize = 64;

/// Settings of the stepping law (lengths in m, times in s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SteppingParams {
    /// A step is taken when `ξ` is this far outside the support polygon.
    pub trigger_margin: f64,
    /// The stance foot's assumed centre of pressure is kept this far inside its sole.
    pub cop_margin: f64,
    /// The landing sole centre is placed this far beyond the predicted touchdown capture point.
    pub landing_margin: f64,
    pub swing_time: f64,
    pub lift_height: f64,
    /// Minimum lateral distance of the sole centres (the feet never overlap).
    pub min_separation: f64,
    /// Reach of the swing sole centre from the stance sole centre, in the stance foot's heading.
    pub max_forward: f64,
    pub max_backward: f64,
    pub max_lateral: f64,
    /// Time of the COG move to the new polygon's centre after touchdown.
    pub settle_time: f64,
    /// Time after a touchdown before another step may start.
    pub min_double_support: f64,
    pub max_steps: usize,
    /// Vertical force (N) on the swing sole that counts as touchdown in the last part of the swing.
    pub touchdown_force: f64,
    /// Gain (1/s) of the swing sole's frame row.
    pub swing_gain: f64,
    /// During the swing, the IK's base pose follows the measured one at every tick (the IK plans the
    /// legs from the real trunk).
    pub anchor_base: bool,
    /// Re-plan the landing point at every tick during the first `replan` fraction of the swing (0: never).
    pub replan: f64,
    /// Where the COG settles after touchdown: 1 the new polygon's centre, 0 the touchdown capture point
    /// (kept 2 cm inside the soles), in between a blend.
    pub settle_blend: f64,
    /// Bandwidth of the joint PD right after touchdown, as a fraction of the controller's (kp scales by
    /// its square, kd by it), back to 1 over `settle_time`.
    pub settle_gain_scale: f64,
    /// Standing: a sole tilt (rad) above which the joint PD is softened to `rock_gain_scale` of its
    /// bandwidth, until `rock_hold` s after the soles are flat again (`rock_gain_scale = 1`: off).
    pub rock_tilt: f64,
    pub rock_gain_scale: f64,
    pub rock_hold: f64,
    /// A sole with less than `unloaded_force` (N) that rolls sideways more than `unloaded_tilt` (rad)
    /// while the capture point is over the other sole is stepped back beside it (`unloaded_tilt = 0`: off).
    pub unloaded_tilt: f64,
    pub unloaded_force: f64,
    /// The swing sole's target is held relative to the measured trunk (mapped into the IK's world), not
    /// in the IK's own world.
    pub trunk_relative_swing: bool,
    /// The fraction of the swing after which a loaded swing sole counts as touchdown.
    pub touchdown_after: f64,
    /// The stance foot's assumed centre of pressure is also kept where its ankle can hold it: within
    /// this fraction of the ankle pitch and roll effort limits over the robot's weight, about the ankle
    /// (0: the sole's extent only).
    pub cop_torque_fraction: f64,
    /// After a step, the next one is taken by the other foot (else by the foot on `ξ`'s side).
    pub alternate: bool,
    /// When the IK is re-anchored at the measured configuration (a step's start, touchdown), this
    /// fraction of the trunk's tilt from upright is removed from the anchor (0: the measured trunk), so
    /// the joint PD keeps pulling the trunk upright as the standing law does.
    pub anchor_level: f64,
    /// At rest after a step's settle, the plan re-anchors the IK where the soles now lie and moves the COG
    /// to the settle goal at the standing height ([`SteppingLaw::recentre`]), then restarts the law (a
    /// fresh budget of steps). False: the IK stays anchored at the touchdown (`NaoBalance-v2`,
    /// `NaoOneLeg-v2`; in `NaoBalance-v2` the budget is the episode's, the one-leg task restarts the law
    /// at the first rest).
    pub recentre: bool,
    /// Whether the rock softening also softens soles rocking back on a corner (the soles' largest roll more
    /// than half their largest pitch, no sole on its toes). False: only on the toes or on an edge; the
    /// diagonal backward pushes (135°, 225°) are then survived as far as without stepping (3.22 N·s instead
    /// of 3.17), the other directions unchanged (docs/control.md). True in every env version so far.
    pub soften_heel_corners: bool,
}

impl Default for SteppingParams {
    fn default() -> Self {
        SteppingParams {
            trigger_margin: 0.015,
            cop_margin: 0.01,
            landing_margin: 0.0,
            swing_time: 0.3,
            lift_height: 0.02,
            min_separation: 0.10,
            max_forward: 0.20,
            max_backward: 0.09,
            max_lateral: 0.20,
            settle_time: 0.8,
            min_double_support: 0.1,
            max_steps: 3,
            touchdown_force: 5.0,
            swing_gain: 40.0,
            anchor_base: false,
            replan: 0.7,
            settle_blend: 1.0,
            settle_gain_scale: 0.2,
            rock_tilt: 0.03,
            rock_gain_scale: 0.5,
            rock_hold: 0.5,
            unloaded_tilt: 0.3,
            unloaded_force: 3.0,
            trunk_relative_swing: false,
            touchdown_after: 0.6,
            cop_torque_fraction: 0.0,
            alternate: false,
            anchor_level: 0.0,
            recentre: true,
            soften_heel_corners: true,
        }
    }
}

impl SteppingParams {
    pub fn validate(&self) -> Result<(), ModelError> {
        let positive = [self.swing_time, self.lift_height, self.min_separation, self.max_forward, self.max_lateral, self.settle_time, self.swing_gain, self.rock_tilt];
        let non_negative = [self.cop_torque_fraction, self.max_backward, self.cop_margin, self.min_double_support, self.rock_hold, self.unloaded_tilt, self.unloaded_force, self.touchdown_force];
        let fractions = [self.anchor_level, self.replan, self.settle_blend, self.touchdown_after];
        let scales = [self.settle_gain_scale, self.rock_gain_scale];
        let ok = positive.iter().all(|x| x.is_finite() && *x > 0.0)
            && non_negative.iter().all(|x| x.is_finite() && *x >= 0.0)
            && fractions.iter().all(|x| (0.0..=1.0).contains(x))
            && scales.iter().all(|x| *x > 0.0 && *x <= 1.0)
            && self.trigger_margin.is_finite()
            && self.landing_margin.is_finite()
            && self.max_lateral >= self.min_separation;
        if !ok {
            return Err(ModelError::Invalid(format!("stepping parameters out of range: {self:?}")));
        }
        Ok(())
    }
}

/// One step as planned and executed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepRecord {
    /// 0 left, 1 right.
    pub swing: usize,
    pub start_time: f64,
    pub touchdown_time: Option<f64>,
    /// Capture point and stance centre of pressure at the start, predicted touchdown capture point.
    pub xi0: Vec2,
    pub stance_cop: Vec2,
    pub xi_predicted: Vec2,
    /// Planned landing sole centre (after clamping) and where the sole centre actually landed.
    pub target: Vec2,
    pub landed: Option<Vec2>,
    /// Tilt (rad) of the landing sole from level at touchdown.
    pub landed_tilt: Option<f64>,
    pub clamped: bool,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Mode {
    Stand,
    Swing { swing: usize, start: f64, from: Vec3, to: Vec3, rot: Mat3, c0: Vec2, cd0: Vec2, p: Vec2 },
    /// `recentred`: the second settle, after [`SteppingLaw::recentre`] (the controller's own gains).
    Settle { start: f64, c0: Vec2, cd0: Vec2, goal: Vec2, z0: f64, zd0: f64, recentred: bool },
}

/// The stepping state machine: each tick it reads the measured state, may re-anchor the controller's IK,
/// and returns the targets and contact flags (left, right) for `BalanceController::compute`.
#[derive(Clone, Debug)]
pub struct SteppingLaw {
    pub params: SteppingParams,
    pub omega: f64,
    pub com_height: f64,
    soles: [usize; 2],
    /// The sole box's centre in the sole frame and its half extents (x, y).
    box_offset: Vec3,
    half: Vec2,
    /// The ankle's reach of the centre of pressure (x, y) about the sole frame's origin: the ankle pitch
    /// and roll effort limits over the robot's weight.
    ankle_reach: Vec2,
    mode: Mode,
    /// The standing COG target (moved to the new polygon's centre after a step).
    pub stand_com: Vec3,
    pub steps: Vec<StepRecord>,
    /// The index in `steps` of the first step since the last restart.
    first_step: usize,
    data: Data,
    /// The controller's own joint PD gains (kp, kd), read at the first step.
    gains: Option<(f64, f64)>,
    soft_until: f64,
    /// Last measured quantities (for logs).
    pub xi: Vec2,
    pub com: Vec3,
    pub com_vel: Vec3,
}

impl SteppingLaw {
    /// The law for `model` standing at `q0` with COG target `com0` and gravity `g` (m/s², positive).
    pub fn new(model: &Model, q0: &[f64], com0: Vec3, g: f64, params: SteppingParams) -> Result<SteppingLaw, ModelError> {
        params.validate()?;
        let soles = [model.frame_id("l_sole")?, model.frame_id("r_sole")?];
        let geom = model.geometries.iter().find(|g| g.name == "l_sole").ok_or_else(|| ModelError::Invalid("no l_sole shape".into()))?;
        let Shape::Box { half_extents } = geom.shape else { return Err(ModelError::Invalid("l_sole is not a box".into())) };
        let sole = &model.frames[soles[0]];
        let in_sole = sole.placement.inverse().compose(&geom.placement);
        let data = Data::new(model);
        let _ = q0;
        let weight = model.total_mass() * g;
        let limit = |name: &str| model.joints.iter().find(|j| j.name == name).map(|j| model.effort_limit[j.idx_v]).unwrap_or(f64::INFINITY);
        let ankle_reach = Vec2::new(limit("LAnklePitch").min(limit("RAnklePitch")), limit("LAnkleRoll").min(limit("RAnkleRoll"))) / weight.max(1e-9);
        let omega = (g / com0.z.max(1e-3)).sqrt();
        Ok(SteppingLaw {
            params,
            omega,
            com_height: com0.z,
            soles,
            box_offset: Vec3::new(in_sole.trans.x, in_sole.trans.y, 0.0),
            half: Vec2::new(half_extents.x, half_extents.y),
            ankle_reach,
            mode: Mode::Stand,
            stand_com: com0,
            // The records of an episode's steps (a budget of `max_steps` per rest; memory up front, so a
            // step's record does not allocate in the loop).
            steps: Vec::with_capacity(STEP_RECORDS),
            first_step: 0,
            data,
            gains: None,
            soft_until: f64::NEG_INFINITY,
            xi: Vec2::zeros(),
            com: com0,
            com_vel: Vec3::zeros(),
        })
    }

    /// A tick of another plan's standing on both soles (the balance task's pause and shift) at time `t`
    /// and the measured `q, v`: the law's standing feedback (the joint PD softened while a sole rocks on
    /// an edge, as in its own standing) and whether it would start a step now — the capture point more
    /// than `trigger_margin` outside the two feet's polygon and a step left (`max_steps` since the last
    /// [`SteppingLaw::restart`]). The plan is the caller's; if this returns true, hand the law this tick
    /// (`update` measures the same state and starts the step).
    pub fn standing_tick(&mut self, model: &Model, t: f64, q: &[f64], v: &[f64], ctrl: &mut BalanceController) -> bool {
        let (_, _, xi, poses) = self.measure_with_soles(model, q, v);
        self.soften_when_rocking(t, &poses, ctrl);
        self.steps.len() - self.first_step < self.params.max_steps && signed_distance(&self.support_polygon(&poses, [true, true]), &xi) > self.params.trigger_margin
    }

    /// The controller's own joint PD gains back (after [`SteppingLaw::standing_tick`] softened them), for
    /// the phases the law has no part in.
    pub fn restore_gains(&mut self, ctrl: &mut BalanceController) {
        if let Some((kp, kd)) = self.gains {
            ctrl.gains.kp = kp;
            ctrl.gains.kd = kd;
        }
        self.soft_until = f64::NEG_INFINITY;
    }

    /// Standing, a sole rocking on an edge (its pitch more than `rock_tilt`; sideways rocking is left to
    /// the PD) softens the joint PD (bandwidth × `rock_gain_scale`) until `rock_hold` s after it is flat
    /// again: the stiff PD slams the heel or toe back down and rolls the unloaded foot.
    fn soften_when_rocking(&mut self, t: f64, poses: &[SE3; 2], ctrl: &mut BalanceController) {
        let p = &self.params;
        let (kp, kd) = self.gains.get_or_insert((ctrl.gains.kp, ctrl.gains.kd)).to_owned();
        let tilt = poses.iter().map(|m| m.rot[(0, 2)].abs().min(1.0).asin()).fold(0.0, f64::max);
        // Rocking on the toes (a sole's z axis pitched toward its x by more than `rock_tilt`), or the soles'
        // largest roll at most half their largest pitch (on an edge, not a corner).
        let edge_or_toes = || {
            let roll = poses.iter().map(|m| m.rot[(1, 2)].abs().min(1.0).asin()).fold(0.0, f64::max);
            poses.iter().any(|m| m.rot[(0, 2)].min(1.0).asin() > p.rock_tilt) || roll <= 0.5 * tilt
        };
        if tilt > p.rock_tilt && (p.soften_heel_corners || edge_or_toes()) {
            self.soft_until = t + p.rock_hold;
        }
        let f = if t < self.soft_until { p.rock_gain_scale } else { 1.0 };
        ctrl.gains.kp = kp * f * f;
        ctrl.gains.kd = kd * f;
    }

    /// Whether the last step's settle is over at `t` (its `settle_time` past, no step under way) and the
    /// COG's last measured horizontal speed is below `speed` (m/s), or `patience` s more have passed.
    pub fn settled(&self, t: f64, speed: f64, patience: f64) -> bool {
        match self.mode {
            Mode::Settle { start, .. } => {
                let after = t - start - self.params.settle_time;
                after >= 0.0 && (self.com_vel.xy().norm() < speed || after >= patience)
            }
            _ => false,
        }
    }

    /// Whether the last settle (the touchdown's, or the one [`SteppingLaw::recentre`] started) is the
    /// second.
    pub fn recentred(&self) -> bool {
        matches!(self.mode, Mode::Settle { recentred: true, .. })
    }

    /// At rest after a step's settle: the IK re-anchored at the measured `q` and the COG moved, over
    /// `settle_time` with the controller's own gains, from where it is to the settle goal at the standing
    /// height. The IK anchored at the touchdown holds the soles where they were at that instant (the stance
    /// sole part-way up on an edge, rocked by the swing), so joints that track it stand the real robot,
    /// its soles flat, with its COG off the goal and low (2.5 cm and 1 cm after a 2.45 N·s backward step);
    /// anchored at rest the IK's soles are where the real ones lie.
    /// The goal is set again from where the soles now lie (a sole that was on an edge at the touchdown
    /// has come down flat since, and the landed one may have slid).
    pub fn recentre(&mut self, model: &Model, t: f64, q: &[f64], v: &[f64], ctrl: &mut BalanceController) {
        let (c, cd, xi, poses) = self.measure_with_soles(model, q, v);
        let goal = self.settle_goal(&poses, &xi);
        self.reanchor(ctrl, q);
        self.mode = Mode::Settle { start: t, c0: c.xy(), cd0: cd.xy(), goal, z0: c.z, zd0: cd.z, recentred: true };
        self.stand_com = Vec3::new(goal.x, goal.y, self.com_height);
    }

    /// Where the COG settles on the soles at `poses` with the capture point at `xi`: the polygon's centre,
    /// or (`settle_blend` < 1) part way there from the capture point (kept 2 cm inside the soles), where
    /// the COG comes to rest with no further push on the ground.
    fn settle_goal(&self, poses: &[SE3; 2], xi: &Vec2) -> Vec2 {
        let centre = (self.sole_centre(&poses[0]) + self.sole_centre(&poses[1])) * 0.5;
        let [a, b] = [self.footprint(&poses[0], 0.02), self.footprint(&poses[1], 0.02)];
        let inner = SmallPolygon::hull(&[a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]]);
        let rest = nearest_point(&inner, xi);
        rest + (centre - rest) * self.params.settle_blend
    }

    /// Back to standing at the last step's settle target with a fresh budget of `max_steps` (the records
    /// of the steps taken are kept), the controller's own joint PD gains restored.
    pub fn restart(&mut self, ctrl: &mut BalanceController) {
        self.restore_gains(ctrl);
        self.mode = Mode::Stand;
        self.first_step = self.steps.len();
    }

    /// The steps taken since the last [`SteppingLaw::restart`] (all of them before the first): those that
    /// count against `max_steps`.
    pub fn steps_since_restart(&self) -> &[StepRecord] {
        &self.steps[self.first_step..]
    }

    /// Whether a step is in its swing.
    pub fn swinging(&self) -> Option<usize> {
        match self.mode {
            Mode::Swing { swing, .. } => Some(swing),
            _ => None,
        }
    }

    /// The sole frames (left, right).
    pub fn sole_frames(&self) -> [usize; 2] {
        self.soles
    }

    /// The footprint (4 corners, CCW) of a sole at pose `m`, shrunk by `shrink`.
    pub fn footprint(&self, m: &SE3, shrink: f64) -> [Vec2; 4] {
        let (hx, hy) = (self.half.x - shrink, self.half.y - shrink);
        [(hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy)].map(|(x, y)| {
            let w = m.act_point(&(self.box_offset + Vec3::new(x, y, 0.0)));
            Vec2::new(w.x, w.y)
        })
    }

    /// Where the stance sole at pose `m` can hold its centre of pressure: its footprint shrunk by
    /// `cop_margin` and (with `cop_torque_fraction > 0`) cut to the ankle's reach about the sole frame's
    /// origin (CCW corners).
    pub fn stance_region(&self, m: &SE3) -> [Vec2; 4] {
        let c = self.params.cop_margin;
        let (mut x0, mut x1) = (self.box_offset.x - self.half.x + c, self.box_offset.x + self.half.x - c);
        let (mut y0, mut y1) = (self.box_offset.y - self.half.y + c, self.box_offset.y + self.half.y - c);
        let f = self.params.cop_torque_fraction;
        if f > 0.0 {
            let r = self.ankle_reach * f;
            (x0, x1) = (x0.max(-r.x).min(0.0), x1.min(r.x).max(0.0));
            (y0, y1) = (y0.max(-r.y).min(0.0), y1.min(r.y).max(0.0));
        }
        [(x1, y1), (x0, y1), (x0, y0), (x1, y0)].map(|(x, y)| {
            let w = m.act_point(&Vec3::new(x, y, 0.0));
            Vec2::new(w.x, w.y)
        })
    }

    /// Re-anchors the controller's IK at the measured `q` (its trunk tilt reduced by `anchor_level`).
    fn reanchor(&self, ctrl: &mut BalanceController, q: &[f64]) {
        if self.params.anchor_level > 0.0 {
            ctrl.reset(&leveled(q, self.params.anchor_level));
        } else {
            ctrl.reset(q);
        }
    }

    /// The trunk (root joint) pose at `q`.
    pub fn base_pose(&mut self, model: &Model, q: &[f64]) -> SE3 {
        forward_kinematics(model, &mut self.data, q);
        self.data.o_m_i[1]
    }

    /// The height of the lowest corner of the soles' bottom faces at `poses`.
    pub fn ground_height(&self, poses: &[SE3; 2]) -> f64 {
        let (hx, hy) = (self.half.x, self.half.y);
        let mut z = f64::INFINITY;
        for m in poses {
            for (x, y) in [(hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy)] {
                z = z.min(m.act_point(&(self.box_offset + Vec3::new(x, y, 0.0))).z);
            }
        }
        z
    }

    /// The sole box's centre (world, horizontal) at pose `m`.
    pub fn sole_centre(&self, m: &SE3) -> Vec2 {
        let w = m.act_point(&self.box_offset);
        Vec2::new(w.x, w.y)
    }

    /// Measured sole poses (left, right) at `q`.
    pub fn sole_poses(&mut self, model: &Model, q: &[f64]) -> [SE3; 2] {
        forward_kinematics(model, &mut self.data, q);
        self.soles_from_kinematics(model)
    }

    /// The sole poses from the joint placements the last kinematics pass left in `data` (each frame as
    /// `update_frame_placements` places it, the two soles only).
    fn soles_from_kinematics(&mut self, model: &Model) -> [SE3; 2] {
        self.soles.map(|f| {
            let frame = &model.frames[f];
            let m = self.data.o_m_i[frame.parent_joint].compose(&frame.placement);
            self.data.o_m_f[f] = m;
            m
        })
    }

    /// [`SteppingLaw::measure`] and [`SteppingLaw::sole_poses`] at the same `q` from one kinematics pass.
    fn measure_with_soles(&mut self, model: &Model, q: &[f64], v: &[f64]) -> (Vec3, Vec3, Vec2, [SE3; 2]) {
        let (c, cd, xi) = self.measure(model, q, v);
        (c, cd, xi, self.soles_from_kinematics(model))
    }

    /// The support polygon of the active soles.
    pub fn support_polygon(&self, poses: &[SE3; 2], active: [bool; 2]) -> SmallPolygon {
        let mut pts = [Vec2::zeros(); 8];
        let mut n = 0;
        for k in 0..2 {
            if active[k] {
                pts[n..n + 4].copy_from_slice(&self.footprint(&poses[k], 0.0));
                n += 4;
            }
        }
        SmallPolygon::hull(&pts[..n])
    }

    /// Plans a step from capture point `xi` with the feet at `poses`: swing foot, stance centre of
    /// pressure, predicted touchdown capture point, landing sole centre (clamped) and whether it was clamped.
    pub fn plan(&self, xi: &Vec2, poses: &[SE3; 2]) -> (usize, Vec2, Vec2, Vec2, bool) {
        let c = [self.sole_centre(&poses[0]), self.sole_centre(&poses[1])];
        let mid = (c[0] + c[1]) * 0.5;
        let lat = (c[0] - c[1]).normalize(); // toward the left foot
        let mut swing = if (xi - mid).dot(&lat) >= 0.0 { 0 } else { 1 };
        if self.params.alternate {
            // After a step the other foot steps: the one just put down carries the weight.
            if let Some(last) = self.steps.last() {
                swing = 1 - last.swing;
            }
        }
        let stance = 1 - swing;
        let p = nearest_point(&SmallPolygon::hull(&self.stance_region(&poses[stance])), xi);
        let (xi_t, target, clamped) = self.landing(swing, xi, &p, &poses[stance], self.params.swing_time);
        (swing, p, xi_t, target, clamped)
    }

    /// The landing sole centre of `swing` for capture point `xi` with the stance foot at `stance_pose` and
    /// its centre of pressure at `p`, `remaining` seconds before touchdown: the predicted touchdown capture
    /// point, the landing point (clamped to the reach and the minimum separation) and whether it was clamped.
    pub fn landing(&self, swing: usize, xi: &Vec2, p: &Vec2, stance_pose: &SE3, remaining: f64) -> (Vec2, Vec2, bool) {
        let xi_t = predicted_capture_point(xi, p, self.omega, remaining.max(0.0));
        let dir = (xi_t - p).try_normalize(1e-9).unwrap_or(Vec2::zeros());
        let want = xi_t + dir * self.params.landing_margin;
        // Clamp in the stance foot's heading: forward axis f, lateral axis l toward the swing side.
        let r = level(&stance_pose.rot);
        let f = Vec2::new(r[(0, 0)], r[(1, 0)]);
        let side = if swing == 0 { 1.0 } else { -1.0 };
        let l = Vec2::new(-f.y, f.x) * side;
        let centre = self.sole_centre(stance_pose);
        let rel = want - centre;
        let (x, y) = (rel.dot(&f), rel.dot(&l));
        let xc = x.clamp(-self.params.max_backward, self.params.max_forward);
        let yc = y.clamp(self.params.min_separation, self.params.max_lateral);
        (xi_t, centre + f * xc + l * yc, xc != x || yc != y)
    }

    /// Measured COG, its velocity and the capture point at `q, v`.
    pub fn measure(&mut self, model: &Model, q: &[f64], v: &[f64]) -> (Vec3, Vec3, Vec2) {
        com_jacobian(model, &mut self.data, q);
        let c = self.data.com;
        // `J_cog v` into a stack buffer, in the sums of nalgebra's product (allocating nothing).
        let mut cd = [0.0; 3];
        super::workspace::gemv_into(&mut cd, &self.data.com_jacobian, v);
        let cd = Vec3::new(cd[0], cd[1], cd[2]);
        let xi = capture_point(&c, &cd, self.omega);
        self.com = c;
        self.com_vel = cd;
        self.xi = xi;
        (c, cd, xi)
    }

    /// Starts a step of sole `swing` (0 left, 1 right) to land its box centre at `target` (horizontal),
    /// with the stance foot's centre of pressure assumed at `cop`; re-anchors the IK at the measured `q`.
    #[allow(clippy::too_many_arguments)]
    pub fn begin_step(&mut self, t: f64, q: &[f64], poses: &[SE3; 2], ctrl: &mut BalanceController, swing: usize, cop: Vec2, xi_predicted: Vec2, target: Vec2, clamped: bool) {
        let from = poses[swing].trans;
        let rot = level(&poses[swing].rot);
        // Sole frame target: the box centre at `target`, on the ground.
        let off = rot * self.box_offset;
        // The ground's height: the lowest corner of the soles' bottom faces (a foot rocking on its toes or
        // heels has its sole frame above the ground, the landing is level on it).
        let ground = self.ground_height(poses);
        let to = Vec3::new(target.x - off.x, target.y - off.y, ground);
        self.reanchor(ctrl, q);
        let (c, cd) = (self.com.xy(), self.com_vel.xy());
        self.mode = Mode::Swing { swing, start: t, from, to, rot, c0: c, cd0: cd, p: cop };
        self.steps.push(StepRecord { swing, start_time: t, touchdown_time: None, xi0: self.xi, stance_cop: cop, xi_predicted, target, landed: None, landed_tilt: None, clamped });
    }

    /// Forces a step now (a voluntary step, e.g. in tests): plans it from the capture point as `update`
    /// does, but with the swing foot and landing point given. Call `measure` at this state first.
    pub fn force_step(&mut self, model: &Model, t: f64, q: &[f64], ctrl: &mut BalanceController, swing: usize, target: Vec2) {
        let poses = self.sole_poses(model, q);
        let cop = nearest_point(&SmallPolygon::hull(&self.stance_region(&poses[1 - swing])), &self.xi);
        let xi_t = predicted_capture_point(&self.xi, &cop, self.omega, self.params.swing_time);
        self.begin_step(t, q, &poses, ctrl, swing, cop, xi_t, target, false);
    }

    /// One tick at time `t`: the measured state `q, v`, the vertical ground force on each sole (N), and the
    /// controller (whose IK is re-anchored when a step starts and at touchdown). Writes the targets into
    /// `targets` (every field; its buffers reused, so a tick allocates nothing once they have the
    /// capacity) and returns the contact flags to set before `compute`.
    #[allow(clippy::too_many_arguments)]
    pub fn update(&mut self, model: &Model, t: f64, q: &[f64], v: &[f64], sole_force: [f64; 2], ctrl: &mut BalanceController, targets: &mut BalanceTargets) -> [bool; 2] {
        let (c, cd, xi, poses) = self.measure_with_soles(model, q, v);
        let p = &self.params;
        // Touchdown.
        if let Mode::Swing { swing, start, .. } = self.mode {
            let s = (t - start) / p.swing_time;
            if s >= 1.0 || (s > p.touchdown_after && sole_force[swing] > p.touchdown_force) {
                let landed = self.sole_centre(&poses[swing]);
                if let Some(rec) = self.steps.last_mut() {
                    rec.touchdown_time = Some(t);
                    rec.landed = Some(landed);
                    rec.landed_tilt = Some(tilt(&poses[swing].rot));
                }
                self.reanchor(ctrl, q);
                let goal = self.settle_goal(&poses, &xi);
                self.mode = Mode::Settle { start: t, c0: c.xy(), cd0: cd.xy(), goal, z0: c.z, zd0: cd.z, recentred: false };
                self.stand_com = Vec3::new(goal.x, goal.y, self.com_height);
            }
        }
        // Trigger.
        let can_step = match self.mode {
            Mode::Stand => true,
            Mode::Settle { start, .. } => t - start >= p.min_double_support,
            Mode::Swing { .. } => false,
        };
        if can_step && self.steps.len() - self.first_step < p.max_steps {
            let poly = self.support_polygon(&poses, [true, true]);
            if signed_distance(&poly, &xi) > p.trigger_margin {
                let (swing, cop, xi_t, target, clamped) = self.plan(&xi, &poses);
                self.begin_step(t, q, &poses, ctrl, swing, cop, xi_t, target, clamped);
            } else if p.unloaded_tilt > 0.0 {
                // A sole that carries (almost) nothing and rolls on an edge while `ξ` is over the other one:
                // step it back beside the loaded foot (a re-placement step) rather than hold it.
                for k in 0..2 {
                    // Sideways roll of the sole (its z axis toward the world's y).
                    let tilt = poses[k].rot[(1, 2)].abs().min(1.0).asin();
                    let other = SmallPolygon::hull(&self.footprint(&poses[1 - k], p.cop_margin));
                    if sole_force[k] < p.unloaded_force && tilt > p.unloaded_tilt && signed_distance(&other, &xi) < 0.0 {
                        let (xi_t, target, clamped) = self.landing(k, &xi, &xi, &poses[1 - k], p.swing_time);
                        self.begin_step(t, q, &poses, ctrl, k, xi, xi_t, target, clamped);
                        break;
                    }
                }
            }
        }
        let p = self.params;
        targets.com = self.stand_com;
        targets.com_vel = Vec3::zeros();
        targets.joints.clear();
        targets.frames.clear();
        let mut flags = [true, true];
        match self.mode {
            Mode::Stand => self.soften_when_rocking(t, &poses, ctrl),
            Mode::Settle { start, c0, cd0, goal, z0, zd0, recentred } => {
                // A softer joint PD right after touchdown (bandwidth scaled by `settle_gain_scale`, back
                // to the controller's own over the settle time): the stiff PD fighting the landing's
                // velocity errors asks for more moment than the soles can take and rolls them.
                // After the recentre, the controller's own.
                let (kp, kd) = self.gains.get_or_insert((ctrl.gains.kp, ctrl.gains.kd)).to_owned();
                let w = ((t - start) / p.settle_time).clamp(0.0, 1.0);
                let f = if recentred { 1.0 } else { p.settle_gain_scale + (1.0 - p.settle_gain_scale) * w };
                ctrl.gains.kp = kp * f * f;
                ctrl.gains.kd = kd * f;
                for k in 0..2 {
                    let (x, vel) = quintic_to_rest(c0[k], cd0[k], goal[k], p.settle_time, t - start);
                    targets.com[k] = x;
                    targets.com_vel[k] = vel;
                }
                // The height too, from where it is at touchdown back to the standing height.
                let (z, zd) = quintic_to_rest(z0, zd0, self.com_height, p.settle_time, t - start);
                targets.com.z = z;
                targets.com_vel.z = zd;
            }
            Mode::Swing { swing, start, from, to, rot, c0, cd0, p: cop } => {
                flags[swing] = false;
                let (kp, kd) = self.gains.get_or_insert((ctrl.gains.kp, ctrl.gains.kd)).to_owned();
                ctrl.gains.kp = kp;
                ctrl.gains.kd = kd;
                let tau_now = t - start;
                if p.replan > 0.0 && tau_now < p.replan * p.swing_time {
                    // Re-plan the landing point from the measured capture point and the time left.
                    let (xi_t, target, clamped) = self.landing(swing, &xi, &cop, &poses[1 - swing], p.swing_time - tau_now);
                    let off = rot * self.box_offset;
                    let to = Vec3::new(target.x - off.x, target.y - off.y, to.z);
                    self.mode = Mode::Swing { swing, start, from, to, rot, c0, cd0, p: cop };
                    if let Some(rec) = self.steps.last_mut() {
                        rec.xi_predicted = xi_t;
                        rec.target = target;
                        rec.clamped = clamped;
                    }
                }
                let Mode::Swing { to, .. } = self.mode else { unreachable!() };
                if p.anchor_base {
                    ctrl.ik.q_des[..7].copy_from_slice(&q[..7]);
                }
                let tau = (t - start).clamp(0.0, p.swing_time);
                let (cc, ccd) = lip_com(&c0, &cd0, &cop, self.omega, tau);
                targets.com = Vec3::new(cc.x, cc.y, self.com_height);
                targets.com_vel = Vec3::new(ccd.x, ccd.y, 0.0);
                let mut position = Vec3::zeros();
                let mut velocity = Vec3::zeros();
                for a in 0..3 {
                    let (x, vel, _) = super::min_jerk(from[a], to[a], p.swing_time, tau);
                    position[a] = x;
                    velocity[a] = vel;
                }
                // Lift bump 64 s³(1 − s)³ (apex `lift_height` at mid-swing, at rest at both ends).
                let s = tau / p.swing_time;
                let bump = 64.0 * (s * (1.0 - s)).powi(3);
                let dbump = 64.0 * 3.0 * (s * (1.0 - s)).powi(2) * (1.0 - 2.0 * s) / p.swing_time;
                position.z += p.lift_height * bump;
                velocity.z += p.lift_height * dbump;
                let mut rotation = rot;
                if p.trunk_relative_swing {
                    // The swing sole's target relative to the measured trunk: mapped into the IK's world by
                    // the IK's trunk pose times the measured one's inverse, so the joints the IK finds put
                    // the sole at the world target from where the trunk really is (a trunk pitched by the
                    // push would otherwise tilt the sole and drag its toe along the ground).
                    let real = self.base_pose(model, q);
                    let ik = self.base_pose(model, &ctrl.ik.q_des);
                    let map = ik.compose(&real.inverse());
                    position = map.act_point(&position);
                    velocity = map.rot * velocity;
                    rotation = map.rot * rot;
                }
                targets.frames.push(FrameRow { frame: self.soles[swing], position, rotation, velocity, angular_velocity: Vec3::zeros(), gain: p.swing_gain });
            }
        }
        flags
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_capture_point_matches_the_lip() {
        // Integrate the LIP c̈ = ω² (c − p) and check the capture point formula and the closed form.
        let (omega, p) = (6.0, Vec2::new(0.05, -0.02));
        let (mut c, mut cd) = (Vec2::new(0.01, 0.0), Vec2::new(0.3, 0.1));
        let xi0 = capture_point(&Vec3::new(c.x, c.y, 0.27), &Vec3::new(cd.x, cd.y, 0.0), omega);
        assert!((xi0 - (c + cd / omega)).norm() < 1e-15);
        let (c0, cd0) = (c, cd);
        let h = 1e-5;
        let steps = 30000;
        for _ in 0..steps {
            // Semi-implicit midpoint (RK2).
            let a = (c - p) * omega * omega;
            let cm = c + cd * (h / 2.0);
            let cdm = cd + a * (h / 2.0);
            c += cdm * h;
            cd += (cm - p) * omega * omega * h;
        }
        let t = steps as f64 * h;
        let xi = c + cd / omega;
        let pred = predicted_capture_point(&xi0, &p, omega, t);
        assert!((xi - pred).norm() < 1e-6, "{xi:?} vs {pred:?}");
        let (lc, lcd) = lip_com(&c0, &cd0, &p, omega, t);
        assert!((lc - c).norm() < 1e-6 && (lcd - cd).norm() < 1e-5, "{lc:?} {c:?}");
        // A capture point on the centre of pressure stays put.
        assert!((predicted_capture_point(&p, &p, omega, 1.0) - p).norm() < 1e-15);
    }

    #[test]
    fn quintic_starts_with_the_given_velocity_and_ends_at_rest() {
        let (x, v) = quintic_to_rest(0.1, 0.4, 0.3, 0.8, 0.0);
        assert!((x - 0.1).abs() < 1e-15 && (v - 0.4).abs() < 1e-15);
        let (x, v) = quintic_to_rest(0.1, 0.4, 0.3, 0.8, 0.8 - 1e-9);
        assert!((x - 0.3).abs() < 1e-8 && v.abs() < 1e-6);
        let h = 1e-6;
        let fd = (quintic_to_rest(0.1, 0.4, 0.3, 0.8, 0.3 + h).0 - quintic_to_rest(0.1, 0.4, 0.3, 0.8, 0.3 - h).0) / (2.0 * h);
        assert!((fd - quintic_to_rest(0.1, 0.4, 0.3, 0.8, 0.3).1).abs() < 1e-6);
    }
}
