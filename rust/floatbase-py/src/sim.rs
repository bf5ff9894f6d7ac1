//! The simulator's bindings: `Sim` (a model on the ground, stepped at a fixed time step) and `SimState`
//! (an exact, picklable snapshot), in the style of `Model`: arguments validated before the core sees
//! them (the keyword options by the core's `SimKwargs` spec, through `args::kwargs`), every core call
//! under `catch_unwind`, numpy in and out; `SimState`'s bytes are the core's `SimState::to_bytes`.
//!
//! A step that diverges raises `floatbase.SimulationDiverged` (a `RuntimeError`); the simulator keeps
//! its last finite state. `step(tau, n)` with `n > 1` releases the GIL for the whole batch.

use crate::args::{self, internal, kwargs, kwargs_dict, spec_error};
use super::{num, unit_blocks, vector, Model, UnitBlock, UNIT_TOL};
use floatbase::sim::{self as core, Drive, SimError, SimKwargs, SimOptions};
use floatbase::spatial::Vec3;
use floatbase::model::FrameKind;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyList, PyString, PyTuple};
use std::panic::{catch_unwind, AssertUnwindSafe};

pyo3::create_exception!(
    floatbase,
    SimulationDiverged,
    PyRuntimeError,
    "A simulation step produced a non-finite state; the simulator keeps its last finite state."
);

fn sim_error(e: SimError) -> PyErr {
    match e {
        SimError::Diverged { .. } => SimulationDiverged::new_err(e.to_string()),
        SimError::Invalid(m) => PyValueError::new_err(m),
    }
}

/// Runs a core call, turning a panic into a `RuntimeError` and a `SimError` into its exception.
#[inline]
fn guarded<T>(f: impl FnOnce() -> Result<T, SimError>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(t)) => Ok(t),
        Ok(Err(e)) => Err(sim_error(e)),
        Err(p) => Err(internal(p)),
    }
}

// ---------------------------------------------------------------------------------------------------------
// Options
// ---------------------------------------------------------------------------------------------------------

/// Everything a `Sim` is built from, besides the model: the options and the ground's tilt (kept as given).
#[derive(Clone, Debug)]
struct Config {
    options: SimOptions,
    ground_tilt: f64,
}

impl Config {
    /// From a dict of `Sim(...)` keyword options (the core's `SimKwargs`).
    fn parse(py: Python<'_>, kw: Option<&Bound<'_, PyDict>>) -> PyResult<Config> {
        let k: SimKwargs = kwargs(py, "Sim", kw, &[])?;
        Ok(Config { options: SimOptions::from_kwargs(&k).map_err(spec_error)?, ground_tilt: k.ground_tilt.unwrap_or(0.0) })
    }

    /// The options as the keyword arguments that rebuild them.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        kwargs_dict(py, &self.options.to_kwargs(self.ground_tilt))
    }
}

fn decode(data: &[u8]) -> PyResult<core::SimState> {
    core::SimState::from_bytes(data).map_err(PyValueError::new_err)
}

// ---------------------------------------------------------------------------------------------------------
// SimState
// ---------------------------------------------------------------------------------------------------------

/// An exact snapshot of a simulation (`Sim.get_state()`): configuration, velocity, time, pending pushes,
/// the last step's contacts (the next step's warm start), the IMU's memory, the noise generator and the
/// position drive's targets and stiffness. `Sim.set_state(state)` replays bit for bit. Picklable; `to_bytes()`/`from_bytes()`.
#[pyclass(module = "floatbase._floatbase", name = "SimState", eq)]
#[derive(Clone, PartialEq)]
pub struct SimState {
    state: core::SimState,
}

#[pymethods]
impl SimState {
    /// Configuration, (nq,).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.state.q)
    }
    /// Velocity, (nv,).
    #[getter]
    fn v<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.state.v)
    }
    /// Simulated time (s).
    #[getter]
    fn time(&self) -> f64 {
        self.state.time
    }
    /// Steps taken since the last reset.
    #[getter]
    fn steps(&self) -> u64 {
        self.state.steps
    }
    /// The snapshot as bytes (the core's versioned format: a header, then postcard; floats bit-exact).
    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.state.to_bytes())
    }
    /// The snapshot `to_bytes()` wrote.
    #[staticmethod]
    fn from_bytes(data: &[u8]) -> PyResult<SimState> {
        Ok(SimState { state: decode(data)? })
    }
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let f = py.get_type::<SimState>().getattr("from_bytes")?;
        (f, (self.to_bytes(py),)).into_pyobject(py)
    }
    fn __copy__(&self) -> SimState {
        self.clone()
    }
    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> SimState {
        self.clone()
    }
    fn __repr__(&self) -> String {
        format!(
            "floatbase.SimState(time={}, steps={}, nq={}, nv={}, contacts={}, pushes={})",
            num(self.state.time),
            self.state.steps,
            self.state.q.len(),
            self.state.v.len(),
            self.state.contacts.len(),
            self.state.pushes.len()
        )
    }
}

// ---------------------------------------------------------------------------------------------------------
// Sim
// ---------------------------------------------------------------------------------------------------------

/// A model on a ground plane, stepped at a fixed time step by a contact-aware integrator.
///
/// `Sim(model, *, dt=0.001, friction=0.8, seed=0, **options)`; see the README's "Simulator" section for
/// the options. The simulator holds its own copy of the model (with the simulator's gravity).
#[pyclass(module = "floatbase._floatbase", name = "Sim")]
pub struct Sim {
    sim: core::Sim,
    model: Py<Model>,
    config: Config,
    units: Vec<UnitBlock>,
    /// The `q` index of each actuated coordinate.
    act_q: Vec<usize>,
    /// Per joint: the name of its body (the first link frame on it), for `contacts()`.
    body_names: Vec<String>,
    fsr_names: Vec<String>,
    has_imu: bool,
}

impl Sim {
    fn build(py: Python<'_>, model: Py<Model>, config: Config) -> PyResult<Sim> {
        let m = model.borrow(py).model.clone();
        let sim = guarded(|| core::Sim::new(m, config.options))?;
        let mm = sim.model();
        let act_q = sim.actuated_dofs().iter().map(|&k| mm.joints[mm.dof_joint[k]].idx_q + (k - mm.joints[mm.dof_joint[k]].idx_v)).collect();
        let body_names = (0..mm.njoints())
            .map(|j| {
                mm.frames
                    .iter()
                    .find(|f| f.parent_joint == j && f.kind == FrameKind::Body)
                    .map(|f| f.name.clone())
                    .unwrap_or_else(|| mm.joints[j].name.clone())
            })
            .collect();
        let fsr_names = mm.declarations.force_pads
            .iter()
            .flat_map(|f| f.frames.iter().map(|&i| mm.frames[i].name.trim_end_matches("_frame").to_string()))
            .collect();
        let has_imu = mm.declarations.imu.is_some();
        let units = unit_blocks(mm);
        Ok(Sim { sim, model, config, units, act_q, body_names, fsr_names, has_imu })
    }

    fn config_vector<'py>(&self, obj: &Bound<'py, PyAny>, name: &str) -> PyResult<super::Vector<'py>> {
        let q = vector(obj, name, self.sim.model().nq)?;
        let s = q.slice();
        for b in &self.units {
            let n = s[b.start..b.start + b.len].iter().map(|x| x * x).sum::<f64>().sqrt();
            if n.is_nan() || (n - 1.0).abs() > UNIT_TOL {
                return Err(PyValueError::new_err(format!("{name}: {} must have unit norm, got {}", b.what, num(n))));
            }
        }
        Ok(q)
    }

    /// Checks a snapshot against this simulator's model, so that restoring it cannot make a step index
    /// out of bounds.
    fn check_state(&self, s: &core::SimState) -> PyResult<()> {
        let m = self.sim.model();
        let bad = |what: String| Err(PyValueError::new_err(format!("the state does not belong to this simulator's model: {what}")));
        if s.q.len() != m.nq || s.v.len() != m.nv {
            return bad(format!("q and v have {} and {} entries, the model {} and {}", s.q.len(), s.v.len(), m.nq, m.nv));
        }
        if s.targets.len() != self.sim.nu() || s.stiffness.len() != self.sim.nu() {
            return bad(format!("{} targets and {} stiffnesses for {} actuators", s.targets.len(), s.stiffness.len(), self.sim.nu()));
        }
        if !s.stiffness.iter().all(|x| (0.0..=1.0).contains(x)) {
            return bad("a stiffness outside [0, 1]".into());
        }
        if s.pushes.iter().any(|p| p.joint == 0 || p.joint >= m.njoints() || p.steps_left == 0) {
            return bad("a push on a body it does not have".into());
        }
        let ng = m.geometries.len();
        if s.contacts.iter().any(|c| c.contact.geometry >= ng || c.contact.joint >= m.njoints()) || s.warm.iter().any(|w| w.0 >= ng) {
            return bad("a contact on a shape it does not have".into());
        }
        if s.q.iter().chain(s.v.iter()).chain(s.targets.iter()).any(|x| !x.is_finite()) {
            return bad("non-finite q, v or targets".into());
        }
        Ok(())
    }

    fn vec3_out<'py>(py: Python<'py>, v: &Vec3) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, v.as_slice())
    }

    fn copy_with_model(&self, py: Python<'_>) -> PyResult<Sim> {
        let m = self.model.borrow(py);
        let model = Py::new(py, Model::build(m.model.clone(), m.source.clone()))?;
        Ok(Sim {
            sim: self.sim.clone(),
            model,
            config: self.config.clone(),
            units: self.units.clone(),
            act_q: self.act_q.clone(),
            body_names: self.body_names.clone(),
            fsr_names: self.fsr_names.clone(),
            has_imu: self.has_imu,
        })
    }
}

#[pymethods]
impl Sim {
    #[new]
    #[pyo3(signature = (model, *, dt = None, friction = None, seed = None, **options))]
    fn new(
        py: Python<'_>,
        model: Py<Model>,
        dt: Option<&Bound<'_, PyAny>>,
        friction: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Sim> {
        let kw = match options {
            Some(o) => o.copy()?,
            None => PyDict::new(py),
        };
        for (k, v) in [("dt", dt), ("friction", friction), ("seed", seed)] {
            if let Some(v) = v {
                kw.set_item(k, v)?;
            }
        }
        let config = Config::parse(py, Some(&kw))?;
        Sim::build(py, model, config)
    }

    /// Rebuilds a pickled simulator: `Sim(model, **options)` then `set_state`.
    #[staticmethod]
    fn _restore(py: Python<'_>, model: Py<Model>, options: &Bound<'_, PyDict>, state: &[u8]) -> PyResult<Sim> {
        let config = Config::parse(py, Some(options))?;
        let mut sim = Sim::build(py, model, config)?;
        let st = decode(state)?;
        sim.check_state(&st)?;
        guarded(|| sim.sim.set_state(&st))?;
        Ok(sim)
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let this = slf.borrow();
        let f = py.get_type::<Sim>().getattr("_restore")?;
        let state = PyBytes::new(py, &this.sim.get_state().to_bytes());
        (f, (this.model.clone_ref(py), this.config.to_dict(py)?, state)).into_pyobject(py)
    }

    fn __copy__(&self, py: Python<'_>) -> PyResult<Sim> {
        self.copy_with_model(py)
    }

    fn __deepcopy__(&self, py: Python<'_>, _memo: &Bound<'_, PyAny>) -> PyResult<Sim> {
        self.copy_with_model(py)
    }

    fn __repr__(&self) -> String {
        format!(
            "floatbase.Sim(model='{}', drive='{}', dt={}, friction={}, time={}, contacts={})",
            self.sim.model().name,
            self.sim.options().actuators.drive.name(),
            num(self.sim.options().dt),
            num(self.sim.options().friction),
            num(self.sim.time()),
            self.sim.contacts().len()
        )
    }

    /// Puts the robot at `q, v` (`v` defaults to zeros) at time 0, with no contacts and no pushes;
    /// without `q`, standing at rest (the NAO's standing posture, the lowest points on the ground).
    /// The position drive's targets become the new posture (the stiffness is kept). `seed` (optional)
    /// restarts the sensor noise.
    #[pyo3(signature = (q = None, v = None, *, seed = None))]
    fn reset(&mut self, q: Option<&Bound<'_, PyAny>>, v: Option<&Bound<'_, PyAny>>, seed: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let seed = seed.map(args::seed).transpose()?;
        let nv = self.sim.model().nv;
        let v = match v {
            Some(v) => Some(vector(v, "v", nv)?.slice().to_vec()),
            None => None,
        };
        let q = match q {
            Some(q) => Some(self.config_vector(q, "q")?.slice().to_vec()),
            None => None,
        };
        let sim = &mut self.sim;
        guarded(|| {
            match q {
                Some(q) => sim.reset_to(&q, v.as_deref().unwrap_or(&vec![0.0; nv]))?,
                None => {
                    sim.reset_standing()?;
                    if let Some(v) = &v {
                        let q = sim.q().to_vec();
                        sim.reset_to(&q, v)?;
                    }
                }
            }
            if let Some(s) = seed {
                sim.seed(s);
            }
            Ok(())
        })
    }

    /// Steps `n` times (default 1) with the actuator command `tau` (`nu`,), the same for every step:
    /// with `drive="torque"` joint torques (N·m), zeros when omitted, clipped to the torque limits inside;
    /// with `drive="position"` joint position targets (rad), the held `targets` when omitted (after a reset
    /// the reset posture). Raises `SimulationDiverged` if a step diverges (the state stays at the last
    /// finite one). With `n > 1` the GIL is released during the batch.
    #[pyo3(signature = (tau = None, n = 1))]
    fn step(&mut self, py: Python<'_>, tau: Option<&Bound<'_, PyAny>>, #[pyo3(from_py_with = crate::args::n_integer)] n: i128) -> PyResult<()> {
        if n < 0 {
            return Err(PyValueError::new_err(format!("n must be >= 0, got {n}")));
        }
        let n = i64::try_from(n).map_err(|_| PyValueError::new_err(format!("n must be at most {}, got {n}", i64::MAX)))?;
        let nu = self.sim.nu();
        let position = self.sim.options().actuators.drive == Drive::Position;
        let sim = &mut self.sim;
        let u = match tau {
            Some(t) => {
                let t = vector(t, if position { "targets" } else { "tau" }, nu)?;
                if n == 1 {
                    return guarded(|| sim.step(t.slice()));
                }
                t.slice().to_vec()
            }
            None if position => sim.targets().to_vec(),
            None => vec![0.0; nu],
        };
        if n == 1 {
            return guarded(|| sim.step(&u));
        }
        py.detach(|| guarded(|| (0..n).try_for_each(|_| sim.step(&u))))
    }

    /// `q` lowered or raised along the ground normal so that its lowest collision point touches the
    /// ground (floating base; otherwise `q` unchanged), (nq,).
    fn on_ground<'py>(&mut self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.config_vector(q, "q")?;
        let sim = &mut self.sim;
        let out = guarded(|| Ok(sim.on_ground(q.slice())))?;
        Ok(PyArray1::from_vec(py, out))
    }

    /// Applies `impulse` (N·s, world frame, (3,)) to a body through its centre of mass, spread evenly
    /// over `duration` seconds (at least one step; default one step). `body` is a frame name of the
    /// model (a link such as 'torso', or a joint); the push acts on the body that carries that frame.
    #[pyo3(signature = (body, impulse, duration = None))]
    fn push(&mut self, body: &Bound<'_, PyAny>, impulse: &Bound<'_, PyAny>, duration: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let name = body
            .cast::<PyString>()
            .map_err(|_| PyValueError::new_err("body must be a link or frame name (str)"))?
            .to_str()?;
        let m = self.sim.model();
        let fid = m.frame_id(name).map_err(|_| PyValueError::new_err(format!("unknown body '{name}': not a frame of the model")))?;
        let joint = m.frames[fid].parent_joint;
        if joint == 0 {
            return Err(PyValueError::new_err(format!("body '{name}' is fixed to the world and cannot be pushed")));
        }
        let j = vector(impulse, "impulse", 3)?;
        let j = Vec3::new(j.slice()[0], j.slice()[1], j.slice()[2]);
        let duration = duration.map(|d| args::non_negative(d, "duration")).transpose()?.unwrap_or(0.0);
        let sim = &mut self.sim;
        guarded(|| sim.push(joint, j, duration))
    }

    /// Sets the position drive's stiffness (`drive="position"` only): one number in [0, 1] for every
    /// actuator, or (`nu`,) of them in `actuated_joint_names` order — the fraction of each joint's effort
    /// limit its PD may use, as the NAO's stiffness. Held until changed (resets keep it); part of the
    /// state. 1 by default.
    fn set_stiffness(&mut self, stiffness: &Bound<'_, PyAny>) -> PyResult<()> {
        let nu = self.sim.nu();
        // A number (also a numpy scalar or 0-d array) is every actuator's.
        let s = if stiffness.is_instance_of::<PyBool>() || stiffness.extract::<f64>().is_ok() {
            vec![args::real(stiffness, "stiffness")?; nu]
        } else {
            vector(stiffness, "stiffness", nu)?.slice().to_vec()
        };
        if let Some(x) = s.iter().find(|x| !(0.0..=1.0).contains(*x)) {
            return Err(PyValueError::new_err(format!("stiffness must be in [0, 1], got {}", num(*x))));
        }
        let sim = &mut self.sim;
        guarded(|| sim.set_stiffness(&s))
    }

    /// Changes options after construction, validated as `Sim(model, **options)` validates them: the
    /// given keywords replace theirs, the others keep their values (`None`: the default). On an error
    /// (`TypeError` for an unknown keyword, `ValueError` naming a bad value) nothing changes. Gravity
    /// applies to the simulated model at once; a changed `seed` restarts the sensor noise.
    #[pyo3(signature = (**options))]
    fn set_options(&mut self, py: Python<'_>, options: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
        let _: SimKwargs = kwargs(py, "Sim.set_options", options, &[])?;
        let merged = self.config.to_dict(py)?;
        if let Some(o) = options {
            merged.update(o.as_mapping())?;
        }
        let config = Config::parse(py, Some(&merged))?;
        let sim = &mut self.sim;
        guarded(|| sim.set_options(config.options))?;
        self.config = config;
        Ok(())
    }

    /// Restarts the sensor-noise stream from `seed`.
    fn seed(&mut self, seed: &Bound<'_, PyAny>) -> PyResult<()> {
        let s = args::seed(seed)?;
        self.sim.seed(s);
        self.config.options.seed = s;
        Ok(())
    }

    /// An exact snapshot (`SimState`); `set_state` restores it.
    fn get_state(&self) -> SimState {
        SimState { state: self.sim.get_state() }
    }

    /// Restores a snapshot of `get_state` (of a simulator of the same model): the future replays bit
    /// for bit.
    fn set_state(&mut self, state: &SimState) -> PyResult<()> {
        self.check_state(&state.state)?;
        let sim = &mut self.sim;
        guarded(|| sim.set_state(&state.state))
    }

    /// The active contacts of the last step: a list of dicts with `body` (the link), `joint`,
    /// `geometry` (the shape's name), `point` (3,) world, `normal` (3,) the ground normal, `force` (3,)
    /// the world force of the ground on the robot (N), `distance` (m, negative when penetrating).
    /// Speculative contacts (within `contact_margin` above the ground) are listed with zero force.
    fn contacts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let m = self.sim.model();
        let out = PyList::empty(py);
        for c in self.sim.contacts() {
            let d = PyDict::new(py);
            d.set_item("body", &self.body_names[c.contact.joint])?;
            d.set_item("joint", &m.joints[c.contact.joint].name)?;
            d.set_item("geometry", &m.geometries[c.contact.geometry].name)?;
            d.set_item("point", Self::vec3_out(py, &c.contact.point))?;
            d.set_item("normal", Self::vec3_out(py, &c.normal))?;
            d.set_item("force", Self::vec3_out(py, &c.force))?;
            d.set_item("distance", c.contact.distance)?;
            out.append(d)?;
        }
        Ok(out)
    }

    /// The contact forces of the last step as arrays: `(points (k, 3), forces (k, 3), distances (k,))`.
    fn contact_arrays<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let cs = self.sim.contacts();
        let k = cs.len();
        let mut p = Vec::with_capacity(3 * k);
        let mut f = Vec::with_capacity(3 * k);
        let mut d = Vec::with_capacity(k);
        for c in cs {
            p.extend_from_slice(c.contact.point.as_slice());
            f.extend_from_slice(c.force.as_slice());
            d.push(c.contact.distance);
        }
        let p = PyArray1::from_vec(py, p).reshape([k, 3])?;
        let f = PyArray1::from_vec(py, f).reshape([k, 3])?;
        (p, f, PyArray1::from_vec(py, d)).into_pyobject(py)
    }

    /// The 8 foot force sensors (N), in `fsr_names` order (left foot FL, FR, RL, RR, then right), from
    /// the last step's contact forces (plus `fsr_noise`); (0,) for a model without the NAO's feet.
    fn fsr<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let sim = &mut self.sim;
        let out = guarded(|| Ok(sim.fsr()))?;
        Ok(PyArray1::from_vec(py, out))
    }

    /// The model's declared IMU (the NAO's torso IMU): a dict with `gyro` (3,) rad/s and `accelerometer` (3,) m/s² (specific force: at
    /// rest it reads +g upwards), each in its sensor frame, plus `gyro_noise`/`accelerometer_noise`.
    fn imu<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        if !self.has_imu {
            return Err(PyValueError::new_err(
                "the model declares no IMU (Model.declare_imu, or Model.declare_nao_sensors for a NAO URDF)",
            ));
        }
        let sim = &mut self.sim;
        let r = guarded(|| Ok(sim.imu()))?.ok_or_else(|| PyValueError::new_err("the model declares no IMU"))?;
        let d = PyDict::new(py);
        d.set_item("gyro", Self::vec3_out(py, &r.gyro))?;
        d.set_item("accelerometer", Self::vec3_out(py, &r.accelerometer))?;
        Ok(d)
    }

    /// Configuration, (nq,) (a copy).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.sim.q())
    }
    /// Velocity, (nv,) (a copy).
    #[getter]
    fn v<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.sim.v())
    }
    /// Simulated time since the last reset (s).
    #[getter]
    fn time(&self) -> f64 {
        self.sim.time()
    }
    /// Steps since the last reset.
    #[getter]
    fn steps(&self) -> u64 {
        self.sim.get_state().steps
    }
    /// Number of actuated coordinates (the length of `tau`).
    #[getter]
    fn nu(&self) -> usize {
        self.sim.nu()
    }
    #[getter]
    fn nq(&self) -> usize {
        self.sim.model().nq
    }
    #[getter]
    fn nv(&self) -> usize {
        self.sim.model().nv
    }
    /// Time step (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.sim.options().dt
    }
    /// Coulomb friction coefficient with the ground.
    #[getter]
    fn friction(&self) -> f64 {
        self.sim.options().friction
    }
    /// Gravity (3,).
    #[getter]
    fn gravity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        Self::vec3_out(py, &self.sim.options().gravity)
    }
    /// The ground's unit normal (3,) (pointing out of the ground).
    #[getter]
    fn ground_normal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        Self::vec3_out(py, &self.sim.options().ground.normal)
    }
    /// The `Model` the simulator was built from (the simulator steps its own copy of it).
    #[getter]
    fn model(&self, py: Python<'_>) -> Py<Model> {
        self.model.clone_ref(py)
    }
    /// Every option as the keyword arguments of `Sim(model, **sim.options())`.
    #[getter]
    fn options<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.config.to_dict(py)
    }
    /// The joint of each entry of `tau` (`nu` names).
    #[getter]
    fn actuated_joint_names(&self) -> Vec<String> {
        let m = self.sim.model();
        self.sim.actuated_dofs().iter().map(|&k| m.joints[m.dof_joint[k]].name.clone()).collect()
    }
    /// The `v` index of each entry of `tau`, (nu,).
    #[getter]
    fn actuated_v_indices(&self) -> Vec<usize> {
        self.sim.actuated_dofs().to_vec()
    }
    /// The `q` index of each entry of `tau`, (nu,).
    #[getter]
    fn actuated_q_indices(&self) -> Vec<usize> {
        self.act_q.clone()
    }
    /// The position drive's targets, (nu,) (a copy): the last targets stepped with `drive="position"`,
    /// the reset posture after a reset.
    #[getter]
    fn targets<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.sim.targets())
    }
    /// The position drive's stiffness per actuator, (nu,) (a copy), each in [0, 1].
    #[getter]
    fn stiffness<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.sim.stiffness())
    }
    /// The torques the drives delivered in the last step, (nu,) N·m (a copy; zeros after a reset): the
    /// command as saturated with `drive="torque"`, the position drive's capped PD torque with
    /// `drive="position"`; passive damping and friction not included.
    #[getter]
    fn drive_torques<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.sim.drive_torques())
    }
    /// What `step` takes: `"torque"` (joint torques) or `"position"` (joint position targets).
    #[getter]
    fn drive(&self) -> &'static str {
        self.sim.options().actuators.drive.name()
    }
    /// Names of the `fsr()` readings.
    #[getter]
    fn fsr_names(&self) -> Vec<String> {
        self.fsr_names.clone()
    }
}

// ---------------------------------------------------------------------------------------------------------
// For the controller bindings (control.rs)
// ---------------------------------------------------------------------------------------------------------

impl Sim {
    /// The core simulator.
    pub(crate) fn core_mut(&mut self) -> &mut core::Sim {
        &mut self.sim
    }
}

/// Simulator options from a dict of `Sim(...)` keyword arguments (`dt`, `friction`, `seed` and the rest),
/// validated as `Sim(...)` does; `None` gives the defaults.
pub(crate) fn options_from_dict(py: Python<'_>, kw: Option<&Bound<'_, PyDict>>) -> PyResult<SimOptions> {
    Ok(Config::parse(py, kw)?.options)
}
