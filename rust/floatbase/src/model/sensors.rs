//! Sensors and named configurations declared with a model (as MuJoCo declares sensors and keyframes in
//! the model file), so that the simulator reads whatever a model declares and knows no robot by name.

use super::{Model, ModelError};

/// An inertial unit: a gyrometer and an accelerometer, each at a frame of the model (readings in that
/// frame's axes).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ImuSensor {
    pub name: String,
    pub gyro_frame: usize,
    pub accelerometer_frame: usize,
}

/// Four force-sensitive pads under a sole shape (front-left, front-right, rear-left, rear-right), each at a
/// frame of the model: they read the normal force of the shape's contacts, spread over the pads.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ForcePads {
    pub name: String,
    pub geometry: usize,
    pub frames: [usize; 4],
}

/// What a model declares beyond its kinematics and dynamics.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Declarations {
    pub imu: Option<ImuSensor>,
    pub force_pads: Vec<ForcePads>,
    /// The configuration `Sim::reset_standing` lowers onto the ground (`nq`); `None`: the neutral one.
    pub standing: Option<Vec<f64>>,
    /// Joints driven by one motor (`super::couplings`).
    pub couplings: Vec<super::JointCoupling>,
}

impl Model {
    /// Declares the model's inertial unit (replacing any), by the names of its two frames.
    pub fn declare_imu(&mut self, name: &str, gyro_frame: &str, accelerometer_frame: &str) -> Result<(), ModelError> {
        let (g, a) = (self.frame_id(gyro_frame)?, self.frame_id(accelerometer_frame)?);
        self.declarations.imu = Some(ImuSensor { name: name.into(), gyro_frame: g, accelerometer_frame: a });
        Ok(())
    }

    /// Declares four force pads under the collision shape `geometry`, by the names of their frames (FL,
    /// FR, RL, RR); pads are read in the order they are declared.
    pub fn declare_force_pads(&mut self, name: &str, geometry: &str, frames: [&str; 4]) -> Result<(), ModelError> {
        let g = self
            .geometries
            .iter()
            .position(|x| x.name == geometry)
            .ok_or_else(|| ModelError::Invalid(format!("no collision shape named '{geometry}'")))?;
        let mut ids = [0; 4];
        for (k, f) in frames.iter().enumerate() {
            ids[k] = self.frame_id(f)?;
        }
        self.declarations.force_pads.retain(|p| p.name != name);
        self.declarations.force_pads.push(ForcePads { name: name.into(), geometry: g, frames: ids });
        Ok(())
    }

    /// Declares the standing configuration (`nq` finite coordinates, unit quaternions where the joints
    /// have them).
    pub fn declare_standing(&mut self, q: &[f64]) -> Result<(), ModelError> {
        if q.len() != self.nq || q.iter().any(|x| !x.is_finite()) {
            return Err(ModelError::Invalid(format!("the standing configuration must have {} finite entries", self.nq)));
        }
        self.declarations.standing = Some(q.to_vec());
        Ok(())
    }

    /// The declared standing configuration, else the neutral one.
    pub fn standing(&self) -> Vec<f64> {
        self.declarations.standing.clone().unwrap_or_else(|| self.neutral())
    }
}
