//! The simulator's bindings: `Sim` (a model on the ground, stepped at a fixed time step) and `SimState`
//! (an exact, picklable snapshot), in the style of `Model`: arguments validated before the core sees
//! them, every core call under `catch_unwind`, numpy in and out.
//!
//! A step that diverges raises `floatbase.SimulationDiverged` (a `RuntimeError`); the simulator keeps
//! its last finite state. `step(tau, n)` with `n > 1` releases the GIL for the whole batch.

use crate::args::unexpected_keyword;
use super::{num, panic_message, unit_blocks, vector, Model, UnitBlock, UNIT_TOL};
use floatbase::contact::{Contact, Ground};
use floatbase::rng::Rng;
use floatbase::sim::sensors::ImuState;
use floatbase::sim::{self as core, ContactForce, Push, SimError, SimOptions};
use floatbase::spatial::Vec3;
use floatbase::model::FrameKind;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList, PyString, PyTuple};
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

fn internal(p: Box<dyn std::any::Any + Send>) -> PyErr {
    PyRuntimeError::new_err(format!(
        "floatbase internal error (please report): {}",
        panic_message(p)
    ))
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

/// The keyword options of `Sim(...)` besides `dt`, `friction` and `seed`, in the order they are listed.
const OPTION_NAMES: [&str; 19] = [
    "gravity",
    "ground_tilt",
    "contact_margin",
    "stabilization",
    "joint_stops",
    "damping",
    "coulomb",
    "coulomb_velocity",
    "armature",
    "torque_limits",
    "speed_torque",
    "kp",
    "kd",
    "gyro_noise",
    "accelerometer_noise",
    "fsr_noise",
    "solver_iterations",
    "solver_tolerance",
    "ground_offset",
];

/// A float option: a real number (int or float, not bool), finite.
fn real(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(PyValueError::new_err(format!("{name} must be a number, got a bool")));
    }
    let x: f64 = obj.extract().map_err(|_| {
        let t = obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
        PyValueError::new_err(format!("{name} must be a number, got {t}"))
    })?;
    if !x.is_finite() {
        return Err(PyValueError::new_err(format!("{name} must be finite, got {x}")));
    }
    Ok(x)
}

fn non_negative(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    let x = real(obj, name)?;
    if x < 0.0 {
        return Err(PyValueError::new_err(format!("{name} must be >= 0, got {}", num(x))));
    }
    Ok(x)
}

fn positive(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    let x = real(obj, name)?;
    if x <= 0.0 {
        return Err(PyValueError::new_err(format!("{name} must be > 0, got {}", num(x))));
    }
    Ok(x)
}

fn boolean(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<bool> {
    obj.extract::<bool>().map_err(|_| {
        let t = obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
        PyValueError::new_err(format!("{name} must be True or False, got {t}"))
    })
}

fn integer(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<i128> {
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(PyValueError::new_err(format!("{name} must be an integer, got a bool")));
    }
    obj.extract::<i128>().map_err(|_| {
        let t = obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
        PyValueError::new_err(format!("{name} must be an integer, got {t}"))
    })
}

fn seed_value(obj: &Bound<'_, PyAny>) -> PyResult<u64> {
    let s = integer(obj, "seed")?;
    u64::try_from(s).map_err(|_| PyValueError::new_err(format!("seed must be an integer in [0, 2**64), got {s}")))
}

/// Everything a `Sim` is built from, besides the model.
#[derive(Clone, Debug)]
struct Config {
    options: SimOptions,
    ground_tilt: f64,
    ground_offset: f64,
}

impl Config {
    fn parse(
        dt: Option<&Bound<'_, PyAny>>,
        friction: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
        kw: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Config> {
        let mut o = SimOptions::default();
        if let Some(x) = dt {
            o.dt = positive(x, "dt")?;
        }
        if let Some(x) = friction {
            o.friction = non_negative(x, "friction")?;
        }
        if let Some(x) = seed {
            o.seed = seed_value(x)?;
        }
        let (mut tilt, mut offset) = (0.0, 0.0);
        if let Some(kw) = kw {
            for (k, v) in kw.iter() {
                let key = k.cast::<PyString>().map_err(|_| PyValueError::new_err("option names must be strings"))?.to_str()?.to_owned();
                let a = &mut o.actuators;
                match key.as_str() {
                    "gravity" => {
                        let g = vector(&v, "gravity", 3)?;
                        let s = g.slice();
                        o.gravity = Vec3::new(s[0], s[1], s[2]);
                    }
                    "ground_tilt" => {
                        tilt = real(&v, "ground_tilt")?;
                        if tilt.abs() >= std::f64::consts::FRAC_PI_2 {
                            return Err(PyValueError::new_err(format!(
                                "ground_tilt must be an angle in radians in (-pi/2, pi/2), got {}",
                                num(tilt)
                            )));
                        }
                    }
                    "ground_offset" => offset = real(&v, "ground_offset")?,
                    "contact_margin" => o.contact_margin = non_negative(&v, "contact_margin")?,
                    "stabilization" => {
                        let x = real(&v, "stabilization")?;
                        if !(0.0..=1.0).contains(&x) {
                            return Err(PyValueError::new_err(format!("stabilization must be in [0, 1], got {}", num(x))));
                        }
                        o.stabilization = x;
                    }
                    "joint_stops" => o.joint_stops = boolean(&v, "joint_stops")?,
                    "damping" => a.damping = non_negative(&v, "damping")?,
                    "coulomb" => a.coulomb = non_negative(&v, "coulomb")?,
                    "coulomb_velocity" => a.coulomb_velocity = positive(&v, "coulomb_velocity")?,
                    "armature" => a.armature = non_negative(&v, "armature")?,
                    "torque_limits" => a.torque_limits = boolean(&v, "torque_limits")?,
                    "speed_torque" => a.speed_torque = boolean(&v, "speed_torque")?,
                    "kp" => a.kp = non_negative(&v, "kp")?,
                    "kd" => a.kd = non_negative(&v, "kd")?,
                    "gyro_noise" => o.gyro_noise = non_negative(&v, "gyro_noise")?,
                    "accelerometer_noise" => o.accelerometer_noise = non_negative(&v, "accelerometer_noise")?,
                    "fsr_noise" => o.fsr_noise = non_negative(&v, "fsr_noise")?,
                    "solver_iterations" => {
                        let n = integer(&v, "solver_iterations")?;
                        if !(1..=1_000_000).contains(&n) {
                            return Err(PyValueError::new_err(format!("solver_iterations must be in [1, 1000000], got {n}")));
                        }
                        o.solver.max_iterations = n as usize;
                    }
                    "solver_tolerance" => o.solver.tolerance = non_negative(&v, "solver_tolerance")?,
                    other => {
                        let accepted: Vec<&str> = ["dt", "friction", "seed"].into_iter().chain(OPTION_NAMES).collect();
                        return Err(unexpected_keyword("Sim", other, &accepted));
                    }
                }
            }
        }
        let mut ground = Ground::tilted_about_x(tilt);
        ground.offset = offset;
        o.ground = ground;
        Ok(Config { options: o, ground_tilt: tilt, ground_offset: offset })
    }

    /// The options as the keyword arguments that rebuild them.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let o = &self.options;
        let a = &o.actuators;
        let d = PyDict::new(py);
        d.set_item("dt", o.dt)?;
        d.set_item("friction", o.friction)?;
        d.set_item("seed", o.seed)?;
        d.set_item("gravity", (o.gravity.x, o.gravity.y, o.gravity.z))?;
        d.set_item("ground_tilt", self.ground_tilt)?;
        d.set_item("ground_offset", self.ground_offset)?;
        d.set_item("contact_margin", o.contact_margin)?;
        d.set_item("stabilization", o.stabilization)?;
        d.set_item("joint_stops", o.joint_stops)?;
        d.set_item("damping", a.damping)?;
        d.set_item("coulomb", a.coulomb)?;
        d.set_item("coulomb_velocity", a.coulomb_velocity)?;
        d.set_item("armature", a.armature)?;
        d.set_item("torque_limits", a.torque_limits)?;
        d.set_item("speed_torque", a.speed_torque)?;
        d.set_item("kp", a.kp)?;
        d.set_item("kd", a.kd)?;
        d.set_item("gyro_noise", o.gyro_noise)?;
        d.set_item("accelerometer_noise", o.accelerometer_noise)?;
        d.set_item("fsr_noise", o.fsr_noise)?;
        d.set_item("solver_iterations", o.solver.max_iterations)?;
        d.set_item("solver_tolerance", o.solver.tolerance)?;
        Ok(d)
    }
}

// ---------------------------------------------------------------------------------------------------------
// SimState and its byte format
// ---------------------------------------------------------------------------------------------------------

const MAGIC: &[u8; 8] = b"FBSIMST1";

/// The generator's state (`Rng::new` of it restores the stream).
fn rng_state(r: &Rng) -> PyResult<u64> {
    Ok(r.state())
}

struct Writer(Vec<u8>);

impl Writer {
    fn u64(&mut self, x: u64) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    fn f64(&mut self, x: f64) {
        self.0.extend_from_slice(&x.to_bits().to_le_bytes());
    }
    fn vec3(&mut self, v: &Vec3) {
        self.f64(v.x);
        self.f64(v.y);
        self.f64(v.z);
    }
    fn f64s(&mut self, xs: &[f64]) {
        self.u64(xs.len() as u64);
        xs.iter().for_each(|&x| self.f64(x));
    }
}

struct Reader<'a> {
    data: &'a [u8],
    at: usize,
}

fn corrupt(what: &str) -> PyErr {
    PyValueError::new_err(format!("not a floatbase SimState: {what}"))
}

impl Reader<'_> {
    fn u64(&mut self) -> PyResult<u64> {
        let b = self.data.get(self.at..self.at + 8).ok_or_else(|| corrupt("truncated data"))?;
        self.at += 8;
        Ok(u64::from_le_bytes(b.try_into().unwrap()))
    }
    fn f64(&mut self) -> PyResult<f64> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn vec3(&mut self) -> PyResult<Vec3> {
        Ok(Vec3::new(self.f64()?, self.f64()?, self.f64()?))
    }
    fn len(&mut self, item_bytes: usize) -> PyResult<usize> {
        let n = self.u64()? as usize;
        if n.saturating_mul(item_bytes) > self.data.len() - self.at {
            return Err(corrupt("truncated data"));
        }
        Ok(n)
    }
    fn f64s(&mut self) -> PyResult<Vec<f64>> {
        let n = self.len(8)?;
        (0..n).map(|_| self.f64()).collect()
    }
    fn index(&mut self) -> PyResult<usize> {
        usize::try_from(self.u64()?).map_err(|_| corrupt("an index out of range"))
    }
    fn byte(&mut self) -> PyResult<u8> {
        let x = self.u64()?;
        u8::try_from(x).map_err(|_| corrupt("a feature index out of range"))
    }
}

fn encode(s: &core::SimState) -> PyResult<Vec<u8>> {
    let mut w = Writer(Vec::with_capacity(1024));
    w.0.extend_from_slice(MAGIC);
    w.f64s(&s.q);
    w.f64s(&s.v);
    w.f64(s.time);
    w.u64(s.steps);
    w.u64(s.pushes.len() as u64);
    for p in &s.pushes {
        w.u64(p.joint as u64);
        w.vec3(&p.force);
        w.u64(p.steps_left as u64);
    }
    w.u64(s.contacts.len() as u64);
    for c in &s.contacts {
        w.u64(c.contact.geometry as u64);
        w.u64(c.contact.feature as u64);
        w.u64(c.contact.joint as u64);
        w.vec3(&c.contact.point);
        w.f64(c.contact.distance);
        w.vec3(&c.normal);
        w.vec3(&c.force);
    }
    w.u64(s.warm.len() as u64);
    for (g, f, l) in &s.warm {
        w.u64(*g as u64);
        w.u64(*f as u64);
        l.iter().for_each(|&x| w.f64(x));
    }
    w.vec3(&s.imu.point_velocity);
    w.vec3(&s.imu.acceleration);
    w.u64(s.imu.initialized as u64);
    w.u64(rng_state(&s.rng)?);
    w.f64s(&s.targets);
    Ok(w.0)
}

fn decode(data: &[u8]) -> PyResult<core::SimState> {
    if data.len() < MAGIC.len() || &data[..MAGIC.len()] != MAGIC {
        return Err(corrupt("wrong header"));
    }
    let mut r = Reader { data, at: MAGIC.len() };
    let q = r.f64s()?;
    let v = r.f64s()?;
    let time = r.f64()?;
    let steps = r.u64()?;
    let n = r.len(40)?;
    let mut pushes = Vec::with_capacity(n);
    for _ in 0..n {
        let joint = r.index()?;
        let force = r.vec3()?;
        let steps_left = r.index()?;
        pushes.push(Push { joint, force, steps_left });
    }
    let n = r.len(128)?;
    let mut contacts = Vec::with_capacity(n);
    for _ in 0..n {
        let geometry = r.index()?;
        let feature = r.byte()?;
        let joint = r.index()?;
        let point = r.vec3()?;
        let distance = r.f64()?;
        let normal = r.vec3()?;
        let force = r.vec3()?;
        contacts.push(ContactForce { contact: Contact { geometry, feature, joint, point, distance }, normal, force });
    }
    let n = r.len(40)?;
    let mut warm = Vec::with_capacity(n);
    for _ in 0..n {
        let g = r.index()?;
        let f = r.byte()?;
        warm.push((g, f, [r.f64()?, r.f64()?, r.f64()?]));
    }
    let point_velocity = r.vec3()?;
    let acceleration = r.vec3()?;
    let initialized = r.u64()? != 0;
    let rng = Rng::new(r.u64()?);
    let targets = r.f64s()?;
    if r.at != data.len() {
        return Err(corrupt("trailing data"));
    }
    Ok(core::SimState {
        q,
        v,
        time,
        steps,
        pushes,
        contacts,
        warm,
        imu: ImuState { point_velocity, acceleration, initialized },
        rng,
        targets,
    })
}

/// An exact snapshot of a simulation (`Sim.get_state()`): configuration, velocity, time, pending pushes,
/// the last step's contacts (the next step's warm start), the IMU's memory, the noise generator and the
/// servo targets. `Sim.set_state(state)` replays bit for bit. Picklable; `to_bytes()`/`from_bytes()`.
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
    /// The snapshot as bytes (a versioned little-endian format; floats bit-exact).
    fn to_bytes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        Ok(PyBytes::new(py, &encode(&self.state)?))
    }
    /// The snapshot `to_bytes()` wrote.
    #[staticmethod]
    fn from_bytes(data: &[u8]) -> PyResult<SimState> {
        Ok(SimState { state: decode(data)? })
    }
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let f = py.get_type::<SimState>().getattr("from_bytes")?;
        (f, (self.to_bytes(py)?,)).into_pyobject(py)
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
        let mm = &sim.model;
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
        let q = vector(obj, name, self.sim.model.nq)?;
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
        let m = &self.sim.model;
        let bad = |what: String| Err(PyValueError::new_err(format!("the state does not belong to this simulator's model: {what}")));
        if s.q.len() != m.nq || s.v.len() != m.nv {
            return bad(format!("q and v have {} and {} entries, the model {} and {}", s.q.len(), s.v.len(), m.nq, m.nv));
        }
        if !s.targets.is_empty() && s.targets.len() != self.sim.nu() {
            return bad(format!("{} servo targets for {} actuated coordinates", s.targets.len(), self.sim.nu()));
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
        let config = Config::parse(dt, friction, seed, options)?;
        Sim::build(py, model, config)
    }

    /// Rebuilds a pickled simulator: `Sim(model, **options)` then `set_state`.
    #[staticmethod]
    fn _restore(py: Python<'_>, model: Py<Model>, options: &Bound<'_, PyDict>, state: &[u8]) -> PyResult<Sim> {
        let kw = options.copy()?;
        let take = |k: &str| -> PyResult<Bound<'_, PyAny>> {
            let v = kw.get_item(k)?.ok_or_else(|| PyValueError::new_err(format!("pickled Sim without '{k}'")))?;
            kw.del_item(k)?;
            Ok(v)
        };
        let (dt, friction, seed) = (take("dt")?, take("friction")?, take("seed")?);
        let config = Config::parse(Some(&dt), Some(&friction), Some(&seed), Some(&kw))?;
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
        let state = PyBytes::new(py, &encode(&this.sim.get_state())?);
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
            "floatbase.Sim(model='{}', dt={}, friction={}, time={}, contacts={})",
            self.sim.model.name,
            num(self.sim.options.dt),
            num(self.sim.options.friction),
            num(self.sim.time()),
            self.sim.contacts().len()
        )
    }

    /// Puts the robot at `q, v` (`v` defaults to zeros) at time 0, with no contacts and no pushes;
    /// without `q`, standing at rest (the NAO's standing posture, the lowest points on the ground).
    /// The servo targets become the new posture. `seed` (optional) restarts the sensor noise.
    #[pyo3(signature = (q = None, v = None, *, seed = None))]
    fn reset(&mut self, q: Option<&Bound<'_, PyAny>>, v: Option<&Bound<'_, PyAny>>, seed: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let seed = seed.map(seed_value).transpose()?;
        let nv = self.sim.model.nv;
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

    /// Steps `n` times (default 1) with the actuator torques `tau` (`nu`,) — zeros when omitted — clipped
    /// to the torque limits inside. Raises `SimulationDiverged` if a step diverges (the state stays at
    /// the last finite one). With `n > 1` the GIL is released during the batch.
    #[pyo3(signature = (tau = None, n = 1))]
    fn step(&mut self, py: Python<'_>, tau: Option<&Bound<'_, PyAny>>, n: i64) -> PyResult<()> {
        if n < 0 {
            return Err(PyValueError::new_err(format!("n must be >= 0, got {n}")));
        }
        let nu = self.sim.nu();
        let sim = &mut self.sim;
        match tau {
            Some(t) => {
                let t = vector(t, "tau", nu)?;
                if n == 1 {
                    return guarded(|| sim.step(t.slice()));
                }
                let t = t.slice().to_vec();
                py.detach(|| guarded(|| (0..n).try_for_each(|_| sim.step(&t))))
            }
            None => {
                let t = vec![0.0; nu];
                if n == 1 {
                    return guarded(|| sim.step(&t));
                }
                py.detach(|| guarded(|| (0..n).try_for_each(|_| sim.step(&t))))
            }
        }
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
        let m = &self.sim.model;
        let fid = m.frame_id(name).map_err(|_| PyValueError::new_err(format!("unknown body '{name}': not a frame of the model")))?;
        let joint = m.frames[fid].parent_joint;
        if joint == 0 {
            return Err(PyValueError::new_err(format!("body '{name}' is fixed to the world and cannot be pushed")));
        }
        let j = vector(impulse, "impulse", 3)?;
        let j = Vec3::new(j.slice()[0], j.slice()[1], j.slice()[2]);
        let duration = duration.map(|d| non_negative(d, "duration")).transpose()?.unwrap_or(0.0);
        let sim = &mut self.sim;
        guarded(|| sim.push(joint, j, duration))
    }

    /// Sets the position-servo targets (`nu`,), in `actuated_joint_names` order, used when `kp` or `kd`
    /// is non-zero; `reset` sets them to the reset posture.
    fn set_targets(&mut self, q_targets: &Bound<'_, PyAny>) -> PyResult<()> {
        let t = vector(q_targets, "q_targets", self.sim.nu())?;
        let sim = &mut self.sim;
        guarded(|| sim.set_targets(t.slice()))
    }

    /// Restarts the sensor-noise stream from `seed`.
    fn seed(&mut self, seed: &Bound<'_, PyAny>) -> PyResult<()> {
        let s = seed_value(seed)?;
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
        let m = &self.sim.model;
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
        self.sim.model.nq
    }
    #[getter]
    fn nv(&self) -> usize {
        self.sim.model.nv
    }
    /// Time step (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.sim.options.dt
    }
    /// Coulomb friction coefficient with the ground.
    #[getter]
    fn friction(&self) -> f64 {
        self.sim.options.friction
    }
    /// Gravity (3,).
    #[getter]
    fn gravity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        Self::vec3_out(py, &self.sim.options.gravity)
    }
    /// The ground's unit normal (3,) (pointing out of the ground).
    #[getter]
    fn ground_normal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        Self::vec3_out(py, &self.sim.options.ground.normal)
    }
    /// The `Model` the simulator was built from (the simulator steps its own copy of it).
    #[getter]
    fn model(&self, py: Python<'_>) -> Py<Model> {
        self.model.clone_ref(py)
    }
    /// Every option as the keyword arguments of `Sim(model, **sim.options)`.
    #[getter]
    fn options<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.config.to_dict(py)
    }
    /// The joint of each entry of `tau` (`nu` names).
    #[getter]
    fn actuated_joint_names(&self) -> Vec<String> {
        let m = &self.sim.model;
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
    /// The current servo targets, (nu,).
    #[getter]
    fn targets<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.sim.get_state().targets)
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
pub(crate) fn options_from_dict<'py>(kw: Option<&Bound<'py, PyDict>>) -> PyResult<SimOptions> {
    let Some(kw) = kw else { return Ok(Config::parse(None, None, None, None)?.options) };
    let rest = kw.copy()?;
    fn take<'py>(d: &Bound<'py, PyDict>, k: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
        let v = d.get_item(k)?;
        if v.is_some() {
            d.del_item(k)?;
        }
        Ok(v)
    }
    let (dt, friction, seed) = (take(&rest, "dt")?, take(&rest, "friction")?, take(&rest, "seed")?);
    Ok(Config::parse(dt.as_ref(), friction.as_ref(), seed.as_ref(), Some(&rest))?.options)
}
