//! The simulator's keyword spec ([`SimKwargs`]: the keyword options of Python's `Sim(model, ...)`, with the
//! defaults of [`SimOptions::default`] and the bounds of [`SimOptions::from_kwargs`]) and the byte format of
//! [`SimState`].

use super::{Drive, SimOptions, SimState};
use crate::contact::Ground;
use crate::spec::{self, de_helpers as de, SpecError};
use serde::{Deserialize, Serialize};

/// The simulator's keyword options, each `None` for its default.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimKwargs {
    /// Time step (s), > 0.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub dt: Option<f64>,
    /// Coulomb friction coefficient, >= 0.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub friction: Option<f64>,
    /// Seed of the sensor noise, in [0, 2**64).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::seed")]
    pub seed: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::vector")]
    pub gravity: Option<[f64; 3]>,
    /// The ground's tilt about the world x axis (rad), in (−π/2, π/2).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub ground_tilt: Option<f64>,
    /// The ground plane's offset along its normal (m).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub ground_offset: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub contact_margin: Option<f64>,
    /// In [0, 1].
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub stabilization: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::boolean")]
    pub joint_stops: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub damping: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub coulomb: Option<f64>,
    /// Positive.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub coulomb_velocity: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub armature: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::boolean")]
    pub torque_limits: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::boolean")]
    pub speed_torque: Option<bool>,
    /// `"torque"` (the default: `step` takes joint torques) or `"position"` (joint position targets,
    /// followed by the stiffness-limited PD of the NAO's motor boards).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::text")]
    pub drive: Option<String>,
    /// The position drive's gains (N·m/rad, N·m·s/rad), >= 0; unused with `drive="torque"`.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub kp: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub kd: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub gyro_noise: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub accelerometer_noise: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub fsr_noise: Option<f64>,
    /// In [1, 1000000].
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::int")]
    pub solver_iterations: Option<i64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub solver_tolerance: Option<f64>,
}

impl SimKwargs {
    /// The keyword names, in order.
    pub fn names() -> &'static [&'static str] {
        spec::field_names::<SimKwargs>()
    }
}

impl SimOptions {
    /// The options of keyword arguments: the defaults for those not given, every value checked (an error
    /// naming the keyword).
    pub fn from_kwargs(k: &SimKwargs) -> Result<SimOptions, SpecError> {
        let mut o = SimOptions::default();
        let non_negative = |name: &str, x: Option<f64>, field: &mut f64| -> Result<(), SpecError> {
            if let Some(x) = x {
                *field = spec::at_least(name, x, 0.0)?;
            }
            Ok(())
        };
        if let Some(x) = k.dt {
            o.dt = spec::positive("dt", x)?;
        }
        non_negative("friction", k.friction, &mut o.friction)?;
        if let Some(s) = k.seed {
            o.seed = s;
        }
        if let Some(g) = k.gravity {
            spec::finite_all("gravity", &g)?;
            o.gravity = g.into();
        }
        let tilt = spec::finite("ground_tilt", k.ground_tilt.unwrap_or(0.0))?;
        if tilt.abs() >= std::f64::consts::FRAC_PI_2 {
            return Err(SpecError::new("ground_tilt", format!("ground_tilt must be an angle in radians in (-pi/2, pi/2), got {}", spec::num(tilt))));
        }
        let mut ground = Ground::tilted_about_x(tilt);
        ground.offset = spec::finite("ground_offset", k.ground_offset.unwrap_or(0.0))?;
        o.ground = ground;
        non_negative("contact_margin", k.contact_margin, &mut o.contact_margin)?;
        if let Some(x) = k.stabilization {
            if !(0.0..=1.0).contains(&spec::finite("stabilization", x)?) {
                return Err(SpecError::new("stabilization", format!("stabilization must be in [0, 1], got {}", spec::num(x))));
            }
            o.stabilization = x;
        }
        let a = &mut o.actuators;
        for (given, field) in [(k.joint_stops, &mut o.joint_stops), (k.torque_limits, &mut a.torque_limits), (k.speed_torque, &mut a.speed_torque)] {
            if let Some(b) = given {
                *field = b;
            }
        }
        non_negative("damping", k.damping, &mut a.damping)?;
        non_negative("coulomb", k.coulomb, &mut a.coulomb)?;
        if let Some(x) = k.coulomb_velocity {
            a.coulomb_velocity = spec::positive("coulomb_velocity", x)?;
        }
        non_negative("armature", k.armature, &mut a.armature)?;
        if let Some(d) = &k.drive {
            a.drive = [Drive::Torque, Drive::Position][spec::choice("drive", d, &Drive::NAMES)?];
        }
        non_negative("kp", k.kp, &mut a.kp)?;
        non_negative("kd", k.kd, &mut a.kd)?;
        non_negative("gyro_noise", k.gyro_noise, &mut o.gyro_noise)?;
        non_negative("accelerometer_noise", k.accelerometer_noise, &mut o.accelerometer_noise)?;
        non_negative("fsr_noise", k.fsr_noise, &mut o.fsr_noise)?;
        if let Some(n) = k.solver_iterations {
            if !(1..=1_000_000).contains(&n) {
                return Err(SpecError::new("solver_iterations", format!("solver_iterations must be in [1, 1000000], got {n}")));
            }
            o.solver.max_iterations = n as usize;
        }
        non_negative("solver_tolerance", k.solver_tolerance, &mut o.solver.tolerance)?;
        Ok(o)
    }

    /// Every keyword option, which [`SimOptions::from_kwargs`] reads back as these options; `ground_tilt`
    /// is the angle the ground was tilted by (it is not recovered from the normal, to keep it exact).
    pub fn to_kwargs(&self, ground_tilt: f64) -> SimKwargs {
        let a = &self.actuators;
        SimKwargs {
            dt: Some(self.dt),
            friction: Some(self.friction),
            seed: Some(self.seed),
            gravity: Some([self.gravity.x, self.gravity.y, self.gravity.z]),
            ground_tilt: Some(ground_tilt),
            ground_offset: Some(self.ground.offset),
            contact_margin: Some(self.contact_margin),
            stabilization: Some(self.stabilization),
            joint_stops: Some(self.joint_stops),
            damping: Some(a.damping),
            coulomb: Some(a.coulomb),
            coulomb_velocity: Some(a.coulomb_velocity),
            armature: Some(a.armature),
            torque_limits: Some(a.torque_limits),
            speed_torque: Some(a.speed_torque),
            drive: Some(a.drive.name().to_string()),
            kp: Some(a.kp),
            kd: Some(a.kd),
            gyro_noise: Some(self.gyro_noise),
            accelerometer_noise: Some(self.accelerometer_noise),
            fsr_noise: Some(self.fsr_noise),
            solver_iterations: Some(self.solver.max_iterations as i64),
            solver_tolerance: Some(self.solver.tolerance),
        }
    }
}

/// The header of [`SimState::to_bytes`]: the format's name and version.
const MAGIC: &[u8; 8] = b"FBSIMST3";

impl SimState {
    /// The state as bytes: a header, then the state in postcard's serde format (floats as their bits).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = MAGIC.to_vec();
        out.extend(postcard::to_allocvec(self).expect("a SimState always serializes"));
        out
    }

    /// The state `to_bytes` wrote, exactly.
    pub fn from_bytes(data: &[u8]) -> Result<SimState, String> {
        let corrupt = |what: &str| format!("not a floatbase SimState: {what}");
        let body = data.strip_prefix(MAGIC.as_slice()).ok_or_else(|| corrupt("wrong header"))?;
        let (state, rest) = postcard::take_from_bytes::<SimState>(body).map_err(|e| corrupt(&e.to_string()))?;
        if !rest.is_empty() {
            return Err(corrupt("trailing data"));
        }
        Ok(state)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_round_trip_and_bad_values_name_their_keyword() {
        assert_eq!(SimOptions::from_kwargs(&SimKwargs::default()).unwrap(), SimOptions::default());
        let k = SimKwargs { ground_tilt: Some(0.1), ground_offset: Some(0.02), drive: Some("position".into()), kp: Some(5.0), seed: Some(7), ..Default::default() };
        let o = SimOptions::from_kwargs(&k).unwrap();
        assert_eq!(SimOptions::from_kwargs(&o.to_kwargs(0.1)).unwrap(), o);
        let e = SimOptions::from_kwargs(&SimKwargs { coulomb_velocity: Some(0.0), ..Default::default() }).unwrap_err();
        assert_eq!((e.keyword.as_str(), e.message.as_str()), ("coulomb_velocity", "coulomb_velocity must be > 0, got 0"));
        let e = SimOptions::from_kwargs(&SimKwargs { dt: Some(f64::NAN), ..Default::default() }).unwrap_err();
        assert_eq!(e.message, "dt must be finite, got NaN");
        assert_eq!(o.actuators.drive, Drive::Position);
        let e = SimOptions::from_kwargs(&SimKwargs { drive: Some("velocity".into()), ..Default::default() }).unwrap_err();
        assert_eq!((e.keyword.as_str(), e.message.as_str()), ("drive", "drive must be one of 'torque', 'position', got 'velocity'"));
        assert_eq!(SimKwargs::names().len(), 23);
    }

    #[test]
    fn state_bytes_round_trip_exactly() {
        let model = crate::Model::nao();
        let mut sim = super::super::Sim::new(model, SimOptions { gyro_noise: 0.01, ..SimOptions::default() }).unwrap();
        sim.reset_standing().unwrap();
        let nu = sim.nu();
        for k in 0..50 {
            if k == 40 {
                sim.push(1, crate::spatial::Vec3::new(1.0, 0.0, 0.0), 0.02).unwrap();
            }
            sim.step(&vec![0.0; nu]).unwrap();
        }
        let mut s = sim.get_state();
        s.v[0] = f64::from_bits(0x7ff8_0000_0000_1234); // a NaN payload survives too
        let b = s.to_bytes();
        let back = SimState::from_bytes(&b).unwrap();
        assert_eq!(back.v[0].to_bits(), s.v[0].to_bits());
        assert_eq!(back.to_bytes(), b);
        assert!(!back.contacts.is_empty() && !back.pushes.is_empty());
        for junk in [&b[..3], &b[..b.len() - 3], b"FBSIMST3"] {
            assert!(SimState::from_bytes(junk).unwrap_err().starts_with("not a floatbase SimState"));
        }
        let mut longer = b.clone();
        longer.push(0);
        assert_eq!(SimState::from_bytes(&longer).unwrap_err(), "not a floatbase SimState: trailing data");
    }
}
