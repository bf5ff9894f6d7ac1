//! The keyword specs of the balance controller's gains ([`BalanceGainsKwargs`]) and the balance task's
//! parameters ([`BalanceTaskKwargs`]): Python's `BalanceController(model, q0, **gains)`,
//! `BalanceTask(model, q0, **params)` and the runs that take both, with the defaults of
//! `BalanceGains::default()` / `BalanceTaskParams::default()` and the bounds of their `from_kwargs`.

use super::balance_task::{BalanceTaskParams, Side};
use crate::control::BalanceGains;
use crate::spec::{self, de_helpers as de, SpecError};
use serde::{Deserialize, Serialize};

/// The balance controller's gains, each `None` for its default; all >= 0, `coulomb_velocity` > 0.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BalanceGainsKwargs {
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub kp: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub kd: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub com_gain: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub posture_gain: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub armature: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub damping: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub coulomb: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub coulomb_velocity: Option<f64>,
}

impl BalanceGainsKwargs {
    /// The keyword names, in order.
    pub fn names() -> &'static [&'static str] {
        spec::field_names::<BalanceGainsKwargs>()
    }
}

impl BalanceGains {
    pub fn from_kwargs(k: &BalanceGainsKwargs) -> Result<BalanceGains, SpecError> {
        let mut g = BalanceGains::default();
        for (name, given, field) in [
            ("kp", k.kp, &mut g.kp),
            ("kd", k.kd, &mut g.kd),
            ("com_gain", k.com_gain, &mut g.com_gain),
            ("posture_gain", k.posture_gain, &mut g.posture_gain),
            ("armature", k.armature, &mut g.armature),
            ("damping", k.damping, &mut g.damping),
            ("coulomb", k.coulomb, &mut g.coulomb),
        ] {
            if let Some(x) = given {
                *field = spec::at_least(name, x, 0.0)?;
            }
        }
        if let Some(x) = k.coulomb_velocity {
            g.coulomb_velocity = spec::positive("coulomb_velocity", x)?;
        }
        Ok(g)
    }

    pub fn to_kwargs(&self) -> BalanceGainsKwargs {
        BalanceGainsKwargs {
            kp: Some(self.kp),
            kd: Some(self.kd),
            com_gain: Some(self.com_gain),
            posture_gain: Some(self.posture_gain),
            armature: Some(self.armature),
            damping: Some(self.damping),
            coulomb: Some(self.coulomb),
            coulomb_velocity: Some(self.coulomb_velocity),
        }
    }
}

/// The balance task's parameters, each `None` for its default: durations (s) in [0, 3600], `lift` (hip,
/// knee, ankle pitch change, rad) within [−π, π], `sides` 1 to 16 stance sides (`"left"`/`"right"`, or
/// one), `com_offset` (m) within 0.2 of the stance foot's centre.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BalanceTaskKwargs {
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub start_pause: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub shift_time: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub lift_time: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub balance_time: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub down_time: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub settle_time: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub back_time: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub pause: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::vector")]
    pub lift: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub lift_roll: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::names", serialize_with = "spec::names_tuple")]
    pub sides: Option<Vec<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::vector")]
    pub com_offset: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "de::real")]
    pub arm_abduction: Option<f64>,
}

impl BalanceTaskKwargs {
    /// The keyword names, in order.
    pub fn names() -> &'static [&'static str] {
        spec::field_names::<BalanceTaskKwargs>()
    }
}

impl Side {
    /// `"left"`/`"l"` or `"right"`/`"r"`, any case; the error names `what`.
    pub fn parse(s: &str, what: &str) -> Result<Side, SpecError> {
        match s.to_ascii_lowercase().as_str() {
            "left" | "l" => Ok(Side::Left),
            "right" | "r" => Ok(Side::Right),
            _ => Err(SpecError::new(what, format!("{what} must be 'left' or 'right', got '{s}'"))),
        }
    }
}

impl BalanceTaskParams {
    pub fn from_kwargs(k: &BalanceTaskKwargs) -> Result<BalanceTaskParams, SpecError> {
        let mut p = BalanceTaskParams::default();
        for (name, given, field) in [
            ("start_pause", k.start_pause, &mut p.start_pause),
            ("shift_time", k.shift_time, &mut p.shift_time),
            ("lift_time", k.lift_time, &mut p.lift_time),
            ("balance_time", k.balance_time, &mut p.balance_time),
            ("down_time", k.down_time, &mut p.down_time),
            ("settle_time", k.settle_time, &mut p.settle_time),
            ("back_time", k.back_time, &mut p.back_time),
            ("pause", k.pause, &mut p.pause),
        ] {
            if let Some(x) = given {
                *field = spec::at_most(name, spec::at_least(name, x, 0.0)?, 3600.0, " s")?;
            }
        }
        if let Some(l) = k.lift {
            spec::finite_all("lift", &l)?;
            if l.iter().any(|x| x.abs() > std::f64::consts::PI) {
                return Err(SpecError::new("lift", "lift: the hip, knee and ankle pitch changes must be within [-pi, pi] rad"));
            }
            p.lift = l;
        }
        if let Some(r) = k.lift_roll {
            p.lift_roll = spec::at_most("lift_roll", spec::at_least("lift_roll", r, 0.0)?, super::balance_task::MAX_LIFT_ROLL, " rad")?;
        }
        if let Some(s) = &k.sides {
            if s.is_empty() || s.len() > 16 {
                return Err(SpecError::new("sides", format!("sides must list 1 to 16 stance sides, got {}", s.len())));
            }
            let what = if s.len() == 1 { "sides" } else { "each entry of sides" };
            p.sides = s.iter().map(|x| Side::parse(x, what).map_err(|e| SpecError::new("sides", e.message))).collect::<Result<_, _>>()?;
        }
        if let Some(o) = k.com_offset {
            spec::finite_all("com_offset", &o)?;
            if o.iter().any(|x| x.abs() > 0.2) {
                return Err(SpecError::new("com_offset", "com_offset must be within 0.2 m of the stance foot's centre"));
            }
            p.com_offset = o;
        }
        if let Some(a) = k.arm_abduction {
            p.arm_abduction = spec::at_most("arm_abduction", spec::at_least("arm_abduction", a, 0.0)?, super::balance_task::MAX_ARM_ABDUCTION, " rad")?;
        }
        Ok(p)
    }

    pub fn to_kwargs(&self) -> BalanceTaskKwargs {
        BalanceTaskKwargs {
            start_pause: Some(self.start_pause),
            shift_time: Some(self.shift_time),
            lift_time: Some(self.lift_time),
            balance_time: Some(self.balance_time),
            down_time: Some(self.down_time),
            settle_time: Some(self.settle_time),
            back_time: Some(self.back_time),
            pause: Some(self.pause),
            lift: Some(self.lift),
            lift_roll: Some(self.lift_roll),
            sides: Some(self.sides.iter().map(|s| s.name().to_string()).collect()),
            com_offset: Some(self.com_offset),
            arm_abduction: Some(self.arm_abduction),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_round_trips_and_errors() {
        assert_eq!(BalanceGains::from_kwargs(&BalanceGainsKwargs::default()).unwrap(), BalanceGains::default());
        assert_eq!(BalanceTaskParams::from_kwargs(&BalanceTaskKwargs::default()).unwrap(), BalanceTaskParams::default());
        let g = BalanceGains { kp: 300.0, ..BalanceGains::default() };
        assert_eq!(BalanceGains::from_kwargs(&g.to_kwargs()).unwrap(), g);
        let p = BalanceTaskParams { sides: vec![Side::Right], lift: [-0.3, 0.6, -0.3], lift_roll: 0.2, ..BalanceTaskParams::default() };
        assert_eq!(BalanceTaskParams::from_kwargs(&p.to_kwargs()).unwrap(), p);
        let e = BalanceGains::from_kwargs(&BalanceGainsKwargs { kd: Some(-2.0), ..Default::default() }).unwrap_err();
        assert_eq!(e.message, "kd must be >= 0, got -2");
        let k = BalanceTaskKwargs { sides: Some(vec!["left".into(), "up".into()]), ..Default::default() };
        assert_eq!(BalanceTaskParams::from_kwargs(&k).unwrap_err().message, "each entry of sides must be 'left' or 'right', got 'up'");
        assert_eq!(BalanceGainsKwargs::names().len(), 8);
        let k = BalanceTaskKwargs { lift_roll: Some(0.5), ..Default::default() };
        assert_eq!(BalanceTaskParams::from_kwargs(&k).unwrap_err().message, "lift_roll must be at most 0.3 rad, got 0.5");
        assert_eq!(BalanceTaskKwargs::names().len(), 13);
    }
}
