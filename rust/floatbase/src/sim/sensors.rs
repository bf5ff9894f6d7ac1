//! Simulated sensors, as the model declares them (`Model::declarations`): an IMU (gyrometer,
//! accelerometer) and force-sensitive pads under a sole.

use super::ContactForce;
use crate::algorithms::compute_joint_jacobians;
use crate::model::{Data, Model};
use crate::spatial::{Mat3, Vec3};

/// What the accelerometer needs from the past: its point's world velocity and acceleration.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ImuState {
    pub point_velocity: Vec3,
    pub acceleration: Vec3,
    pub initialized: bool,
}

impl ImuState {
    /// The classical acceleration of the accelerometer point over the last step, by difference.
    pub fn update(&mut self, point_velocity: Vec3, dt: f64) {
        self.acceleration = (point_velocity - self.point_velocity) / dt;
        self.point_velocity = point_velocity;
        self.initialized = true;
    }
}

/// Gyrometer (rad/s) and accelerometer (specific force, m/s²), each in its own sensor frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuReading {
    pub gyro: Vec3,
    pub accelerometer: Vec3,
}

/// World linear velocity of frame `frame`'s origin (leaves `data` at `q` with world Jacobian columns).
pub fn frame_point_velocity(model: &Model, data: &mut Data, q: &[f64], v: &[f64], frame: usize) -> Vec3 {
    compute_joint_jacobians(model, data, q);
    point_velocity_from_columns(model, data, frame, v)
}

/// The same from the placements and world columns already in `data`.
pub fn point_velocity_from_columns(model: &Model, data: &Data, frame: usize, v: &[f64]) -> Vec3 {
    let f = &model.frames[frame];
    let p = data.o_m_i[f.parent_joint].act_point(&f.placement.trans);
    let mut out = Vec3::zeros();
    let mut i = f.parent_joint;
    while i != 0 {
        let j = &model.joints[i];
        for k in j.idx_v..j.idx_v + j.nv() {
            let s = &data.o_s[k];
            out += (s.lin + s.ang.cross(&p)) * v[k];
        }
        i = j.parent;
    }
    out
}

/// The IMU's readings at `q, v` given its state; `gravity` is the world gravity vector.
pub fn imu_reading(model: &Model, data: &mut Data, q: &[f64], v: &[f64], frames: (usize, usize), state: &ImuState, gravity: &Vec3) -> ImuReading {
    let (gyro_frame, acc_frame) = frames;
    compute_joint_jacobians(model, data, q);
    let f = &model.frames[gyro_frame];
    let mut w = Vec3::zeros();
    let mut i = f.parent_joint;
    while i != 0 {
        let j = &model.joints[i];
        for k in j.idx_v..j.idx_v + j.nv() {
            w += data.o_s[k].ang * v[k];
        }
        i = j.parent;
    }
    let r_gyro: Mat3 = data.o_m_i[f.parent_joint].rot * f.placement.rot;
    let fa = &model.frames[acc_frame];
    let r_acc: Mat3 = data.o_m_i[fa.parent_joint].rot * fa.placement.rot;
    // An accelerometer measures a − g (at rest it reads +9.81 upwards).
    let a = if state.initialized { state.acceleration } else { Vec3::zeros() };
    ImuReading { gyro: r_gyro.transpose() * w, accelerometer: r_acc.transpose() * (a - gravity) }
}

/// A sole shape with four force-sensitive pads (front-left, front-right, rear-left, rear-right), from a
/// model's `ForcePads` declaration.
#[derive(Clone, Debug, PartialEq)]
pub struct Foot {
    pub sole_geometry: usize,
    pub fsr_frames: [usize; 4],
}

impl Foot {
    /// The four sensor forces (N): the sole's normal force spread over the sensors with the least-squares
    /// distribution that has the same total and centre of pressure (`f = Aᵀ (A Aᵀ)⁻¹ [F, 0, 0]`), clipped
    /// at zero (a sensor only pushes) and rescaled to the total.
    pub fn fsr(&self, data: &Data, contacts: &[ContactForce], tangents: (Vec3, Vec3)) -> [f64; 4] {
        let mut total = 0.0;
        let mut cop = Vec3::zeros();
        for c in contacts.iter().filter(|c| c.contact.geometry == self.sole_geometry) {
            let fn_ = c.force.dot(&c.normal).max(0.0);
            total += fn_;
            cop += c.contact.point * fn_;
        }
        if total <= 0.0 {
            return [0.0; 4];
        }
        cop /= total;
        let (t1, t2) = tangents;
        let mut xy = [[0.0; 2]; 4];
        for (k, &f) in self.fsr_frames.iter().enumerate() {
            let d = data.o_m_f[f].trans - cop;
            xy[k] = [t1.dot(&d), t2.dot(&d)];
        }
        // A Aᵀ for rows [1, x, y].
        let mut aat = Mat3::zeros();
        for p in &xy {
            let row = Vec3::new(1.0, p[0], p[1]);
            aat += row * row.transpose();
        }
        let y = aat.try_inverse().map(|m| m * Vec3::new(total, 0.0, 0.0)).unwrap_or(Vec3::new(total / 4.0, 0.0, 0.0));
        let mut f = [0.0; 4];
        for k in 0..4 {
            f[k] = (y[0] + y[1] * xy[k][0] + y[2] * xy[k][1]).max(0.0);
        }
        let s: f64 = f.iter().sum();
        if s > 0.0 {
            f.iter_mut().for_each(|x| *x *= total / s);
        }
        f
    }
}
