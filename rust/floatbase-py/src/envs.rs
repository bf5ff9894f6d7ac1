//! The environments' bindings (issue 5), in the style of `Model` and `Sim`: every argument is validated
//! (a `ValueError` naming it; the configuration by the core's spec), every core call runs under
//! `catch_unwind`, numpy in and out.
//!
//! - `NaoEnvCore(config)`: one NAO environment (`floatbase::envs::NaoEnv`); `step` releases the GIL.
//! - `VecEnvCore(config, num_envs, num_threads)`: a batch stepped on a thread pool with next-step
//!   autoreset (`floatbase::envs::VecEnv`); `reset`, `step` and `reset_done` release the GIL.
//!
//! `config` is a dict whose keys are the Python environments' keyword arguments (the core's `EnvKwargs`,
//! `ENV_CONFIG_KEYS`); an unknown one is Python's `TypeError`. Observations are float32 and clipped to the bounds of the observation space
//! (`observation_low`, `observation_high`: physical ranges the robot reaches only in a violent fall);
//! actions are clipped to [−1, 1] once, by the core (`NaoEnv::step`), so the `previous_action` entries stay in
//! the space too.

use crate::args::{entries, err, integer_in, internal, kwargs, kwargs_dict, spec_error, type_name};
use super::{num, shape_str};
use floatbase::algorithms::center_of_mass;
use floatbase::envs::{EnvConfig, EnvKwargs, NaoEnv, PushKwargs, RandomPushKwargs, ScriptedPush, StepOutcome, VecEnv};
use floatbase::tasks::support::{normal_load, SupportPolygon};
use floatbase::Data;
use numpy::{PyArray1, PyArray2, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::{PyIndexError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyDict, PyList, PyString, PyTuple};
use std::panic::{catch_unwind, AssertUnwindSafe};

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NaoEnvCore>()?;
    m.add_class::<VecEnvCore>()?;
    m.add("ENV_CONFIG_KEYS", EnvKwargs::names().to_vec())?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------------------
// Argument helpers
// ---------------------------------------------------------------------------------------------------------



/// A core call under `catch_unwind`: a panic becomes a `RuntimeError`, the core's `Err` a `ValueError`.
fn guarded<T>(f: impl FnOnce() -> Result<T, String>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(t)) => Ok(t),
        Ok(Err(e)) => Err(PyValueError::new_err(e)),
        Err(p) => Err(internal(p)),
    }
}



fn seed_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<u64>> {
    match obj {
        None => Ok(None),
        Some(o) if o.is_none() => Ok(None),
        Some(o) => Ok(Some(integer_in(o, "seed", 0, u64::MAX as i128)? as u64)),
    }
}

// ---------------------------------------------------------------------------------------------------------
// Configuration
// ---------------------------------------------------------------------------------------------------------

/// What Python's renderer reads, besides the core's keywords (listed among the accepted ones).
const RENDER_KEYS: [&str; 3] = ["render_mode", "render_width", "render_height"];

/// An `EnvConfig` from a dict of keyword arguments (the core's `EnvKwargs`; a `None` value keeps the
/// default); an unknown keyword is the `TypeError` of `callable`.
fn parse_config(py: Python<'_>, callable: &str, config: Option<&Bound<'_, PyAny>>) -> PyResult<EnvConfig> {
    let dict = match config.filter(|c| !c.is_none()) {
        None => None,
        Some(c) => Some(c.cast::<PyDict>().map_err(|_| PyValueError::new_err(format!("config must be a dict of keyword arguments, got {}", type_name(c))))?),
    };
    EnvConfig::from_kwargs(&kwargs::<EnvKwargs>(py, callable, dict, &RENDER_KEYS)?).map_err(spec_error)
}

/// The full configuration as a dict of keyword arguments (what `parse_config` reads back).
fn config_dict<'py>(py: Python<'py>, c: &EnvConfig) -> PyResult<Bound<'py, PyDict>> {
    kwargs_dict(py, &c.to_kwargs())
}

/// The scripted pushes of `reset(pushes=...)`: a list of dicts `{time, body, impulse, duration}` (the
/// core's `PushKwargs`; `duration` defaults to the configured push duration), checked by the core.
fn parse_pushes(obj: Option<&Bound<'_, PyAny>>, env: &NaoEnv) -> PyResult<Option<Vec<ScriptedPush>>> {
    let obj = match obj {
        None => return Ok(None),
        Some(o) if o.is_none() => return Ok(None),
        Some(o) => o,
    };
    if obj.is_instance_of::<PyDict>() || obj.is_instance_of::<PyString>() {
        return err(format!("pushes must be a list of dicts {{time, body, impulse, duration}}, got a {}", type_name(obj)));
    }
    let it = obj.try_iter().map_err(|_| PyValueError::new_err(format!("pushes must be a list of dicts {{time, body, impulse, duration}}, got {}", type_name(obj))))?;
    let mut out = Vec::new();
    for (i, p) in it.enumerate() {
        let p = p?;
        let d = p.cast::<PyDict>().map_err(|_| PyValueError::new_err(format!("pushes[{i}] must be a dict {{time, body, impulse, duration}}, got {}", type_name(&p))))?;
        let name = format!("pushes[{i}]");
        let k: PushKwargs = entries(obj.py(), &name, d)?;
        out.push(ScriptedPush::from_kwargs(&k, &name, &env.sim().model(), env.config.pushes.duration).map_err(spec_error)?);
    }
    Ok(Some(out))
}

// ---------------------------------------------------------------------------------------------------------
// Observation bounds, actions, outputs
// ---------------------------------------------------------------------------------------------------------

/// Bounds of each observation entry (float32), by name: sensor ranges wide enough for anything short of a
/// violent fall (the observation is clipped to them).
fn observation_bounds(env: &NaoEnv) -> (Vec<f32>, Vec<f32>) {
    let model = env.sim().model();
    let names = env.observation_names();
    let mut lo = Vec::with_capacity(names.len());
    let mut hi = Vec::with_capacity(names.len());
    for n in &names {
        let (a, b) = if n.starts_with("gyro_") {
            (-GYRO_MAX, GYRO_MAX)
        } else if n.starts_with("accelerometer_") {
            (-ACCELEROMETER_MAX, ACCELEROMETER_MAX)
        } else if n.starts_with("gravity_") || n.starts_with("previous_action_") {
            (-1.0, 1.0)
        } else if let Some(j) = n.strip_prefix("q_") {
            match model.joints.iter().find(|jt| jt.name == j) {
                Some(jt) => {
                    let (l, u) = (model.lower_limit[jt.idx_q], model.upper_limit[jt.idx_q]);
                    if l.is_finite() && u.is_finite() {
                        (l - JOINT_MARGIN, u + JOINT_MARGIN)
                    } else {
                        (-std::f64::consts::TAU, std::f64::consts::TAU)
                    }
                }
                None => (-std::f64::consts::TAU, std::f64::consts::TAU),
            }
        } else if n.starts_with("qd_") {
            (-JOINT_VELOCITY_MAX, JOINT_VELOCITY_MAX)
        } else if n.starts_with("fsr_") {
            (0.0, FSR_MAX)
        } else if n.starts_with("contact_") || n.starts_with("phase_") {
            (0.0, 1.0)
        } else if n.starts_with("com_") {
            (-1.0, 1.0)
        } else {
            (-1e3, 1e3)
        };
        lo.push(a as f32);
        hi.push(b as f32);
    }
    (lo, hi)
}

/// rad/s: the NAO's gyrometers saturate near 8.7 rad/s (500 °/s); a tumbling fall stays well under this.
const GYRO_MAX: f64 = 50.0;
/// m/s²: an impact with the ground (a velocity change within one 1 ms step) can exceed this; clipped.
const ACCELEROMETER_MAX: f64 = 500.0;
/// rad beyond the joint limits (joint stops are compliant within a step, plus encoder noise).
const JOINT_MARGIN: f64 = 0.1;
/// rad/s (the NAO's joint speed limits are 4–10 rad/s).
const JOINT_VELOCITY_MAX: f64 = 50.0;
/// N per force sensor (the NAO weighs 54 N).
const FSR_MAX: f64 = 500.0;

fn clip_into(dst: &mut [f32], src: &[f32], lo: &[f32], hi: &[f32]) {
    for (k, (d, s)) in dst.iter_mut().zip(src).enumerate() {
        *d = s.clamp(lo[k], hi[k]);
    }
}

static NP_ASCONTIGUOUS: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
static NP_ASARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
static NP_FLOAT64: PyOnceLock<Py<PyAny>> = PyOnceLock::new();

/// An action (or a batch) as float32: a real-valued array (float or integer dtype) of exactly `shape`,
/// finite. Errors name `name` and the problem. The clip to [−1, 1] is the core's (`NaoEnv::step`); here
/// values only saturate at float32's range, so a finite float64 stays finite.
fn actions_arg(obj: &Bound<'_, PyAny>, name: &str, shape: &[usize]) -> PyResult<Vec<f32>> {
    let py = obj.py();
    let want = shape_str(shape);
    let arr = match obj.cast::<PyUntypedArray>() {
        Ok(a) => a.clone(),
        Err(_) => {
            let asarray = NP_ASARRAY.import(py, "numpy", "asarray")?;
            let a = asarray.call1((obj,)).map_err(|e| PyValueError::new_err(format!("{name} must be an array of shape {want}: {e}")))?;
            a.cast_into::<PyUntypedArray>().map_err(|_| PyValueError::new_err(format!("{name} must be an array of shape {want}")))?
        }
    };
    let dt = arr.dtype();
    let kind = dt.kind();
    if !matches!(kind, b'f' | b'i' | b'u') {
        return err(format!("{name} must be an array of real numbers (a float dtype, float32 preferred), got dtype {dt}"));
    }
    if arr.shape() != shape {
        return err(format!("{name} must have shape {want}, got {}", shape_str(arr.shape())));
    }
    let contiguous = NP_ASCONTIGUOUS.import(py, "numpy", "ascontiguousarray")?;
    let f64_ = NP_FLOAT64.import(py, "numpy", "float64")?;
    let a = contiguous.call1((&arr, f64_))?;
    let a = a.cast_into::<PyArrayDyn<f64>>().map_err(|_| PyValueError::new_err(format!("{name}: could not read it as float64")))?;
    let ro = a.readonly();
    let s = ro.as_slice().map_err(|_| PyValueError::new_err(format!("{name}: could not read it as float64")))?;
    if let Some(k) = s.iter().position(|x| !x.is_finite()) {
        let at = if shape.len() == 2 { format!("[{}, {}]", k / shape[1], k % shape[1]) } else { format!("[{k}]") };
        return err(format!("{name} contains NaN or inf (at {name}{at} = {})", s[k]));
    }
    Ok(s.iter().map(|x| x.clamp(f32::MIN as f64, f32::MAX as f64) as f32).collect())
}

/// The info dict of one step: every reward term (`reward_<term>`), the pushes applied during the step
/// (`pushes`: dicts `{time, body, impulse, duration}`), the task `phase`, `diverged`, the `failure` that
/// ended the episode (`"diverged"`, `"fallen"`, `"lifted_sole_down"`; None while it goes on or when it is
/// truncated) and the simulated `time` at the step's end.
fn info_dict<'py>(py: Python<'py>, out: &StepOutcome, time: f64) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let t = &out.terms;
    d.set_item("reward_alive", t.alive)?;
    d.set_item("reward_com_margin", t.com_margin)?;
    d.set_item("reward_upright", t.upright)?;
    d.set_item("reward_effort", t.effort)?;
    d.set_item("reward_residual", t.residual)?;
    d.set_item("reward_fall", t.fall)?;
    let pushes = PyList::empty(py);
    for p in &out.pushes {
        let e = PyDict::new(py);
        e.set_item("time", p.time)?;
        e.set_item("body", &p.body)?;
        e.set_item("impulse", PyArray1::from_slice(py, &p.impulse))?;
        e.set_item("duration", p.duration)?;
        pushes.append(e)?;
    }
    d.set_item("pushes", pushes)?;
    d.set_item("phase", out.phase)?;
    d.set_item("diverged", out.diverged)?;
    d.set_item("failure", out.failure.map(|f| f.name()))?;
    d.set_item("time", time)?;
    Ok(d)
}

/// What a renderer (or a plot) needs of one environment: `{q (nq,), v (nv,), com (3,), contacts (k, 3)
/// loaded contact points, support, time}`, from the simulated (randomized) robot.
fn render_state<'py>(py: Python<'py>, env: &NaoEnv, data: &mut Data) -> PyResult<Bound<'py, PyDict>> {
    let sim = env.sim();
    let d = PyDict::new(py);
    d.set_item("q", PyArray1::from_slice(py, sim.q()))?;
    d.set_item("v", PyArray1::from_slice(py, sim.v()))?;
    let com = guarded(|| Ok(center_of_mass(&sim.model(), data, sim.q())))?;
    d.set_item("com", PyArray1::from_slice(py, com.as_slice()))?;
    let pts: Vec<f64> = sim
        .contacts()
        .iter()
        .filter(|c| normal_load(c).is_some())
        .flat_map(|c| [c.contact.point.x, c.contact.point.y, c.contact.point.z])
        .collect();
    let k = pts.len() / 3;
    d.set_item("contacts", PyArray1::from_vec(py, pts).reshape([k, 3])?)?;
    // The support polygon: the hull of the loaded contacts (the reward's), counter-clockwise (m, 2).
    let mut support = SupportPolygon::default();
    let hull = support.from_contacts(sim.contacts());
    d.set_item("support", PyArray1::from_vec(py, hull.iter().flat_map(|p| *p).collect()).reshape([hull.len(), 2])?)?;
    d.set_item("time", sim.time())?;
    Ok(d)
}

fn matrix_f32<'py>(py: Python<'py>, data: &[f32], rows: usize, cols: usize) -> PyResult<Bound<'py, PyArray2<f32>>> {
    PyArray1::from_slice(py, data).reshape([rows, cols])
}

// ---------------------------------------------------------------------------------------------------------
// NaoEnvCore
// ---------------------------------------------------------------------------------------------------------

/// One NAO environment (the core of `floatbase.envs.NaoEnv`): `NaoEnvCore(config)` with `config` a dict
/// of the environment's keyword arguments (`ENV_CONFIG_KEYS`; an unknown one is a `TypeError`).
///
/// `reset(seed=None, pushes=None)` returns the first observation (float32); `step(action)` returns
/// `(observation, reward, terminated, truncated, info)` with the GIL released while it runs.
/// `copy.deepcopy` clones the whole state (the next steps are identical); pickling rebuilds from the
/// configuration (a fresh environment, reset with seed 0).
#[pyclass(module = "floatbase._floatbase", name = "NaoEnvCore")]
pub struct NaoEnvCore {
    env: NaoEnv,
    low: Vec<f32>,
    high: Vec<f32>,
    data: Data,
}

impl NaoEnvCore {
    fn build(config: EnvConfig) -> PyResult<NaoEnvCore> {
        let env = guarded(|| NaoEnv::new(config))?;
        let (low, high) = observation_bounds(&env);
        let data = Data::new(&env.sim().model());
        Ok(NaoEnvCore { env, low, high, data })
    }

    fn obs<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        let mut o = vec![0.0f32; self.low.len()];
        clip_into(&mut o, self.env.observation(), &self.low, &self.high);
        PyArray1::from_vec(py, o)
    }
}

#[pymethods]
impl NaoEnvCore {
    #[new]
    #[pyo3(signature = (config = None))]
    fn new(py: Python<'_>, config: Option<&Bound<'_, PyAny>>) -> PyResult<NaoEnvCore> {
        NaoEnvCore::build(parse_config(py, "NaoEnv", config)?)
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let cfg = config_dict(py, &slf.borrow().env.config)?;
        PyTuple::new(py, [slf.get_type().into_any(), PyTuple::new(py, [cfg])?.into_any()])
    }

    fn __copy__(&self) -> NaoEnvCore {
        self.__deepcopy__(None)
    }

    #[pyo3(signature = (_memo = None))]
    fn __deepcopy__(&self, _memo: Option<&Bound<'_, PyAny>>) -> NaoEnvCore {
        NaoEnvCore { env: self.env.clone(), low: self.low.clone(), high: self.high.clone(), data: self.data.clone() }
    }

    fn __repr__(&self) -> String {
        let c = &self.env.config;
        format!(
            "NaoEnvCore(task='{}', base='{}', residual='{}', residual_scale={}, control_hz={}, action_dim={}, observation_dim={})",
            c.task.name(),
            c.base.name(),
            c.residual.name(),
            num(c.residual_scale),
            num(c.control_hz),
            self.env.action_dim(),
            self.low.len()
        )
    }

    /// Starts an episode and returns its first observation: reseeded when `seed` is given (else the
    /// random stream continues); `pushes` (a list of `{time, body, impulse, duration}`) replaces the
    /// episode's random pushes. Nothing changes when an argument is invalid.
    #[pyo3(signature = (seed = None, pushes = None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<&Bound<'py, PyAny>>, pushes: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let seed = seed_arg(seed)?;
        let pushes = parse_pushes(pushes, &self.env)?;
        let env = &mut self.env;
        guarded(|| env.reset(seed, pushes).map(|_| ()))?;
        Ok(self.obs(py))
    }

    /// Sets the random pushes' distribution while the env runs (a push curriculum): `push_impulse`,
    /// `push_interval`, `push_probability`, as the constructor's keywords (an unknown one is a `TypeError`,
    /// a bad value a `ValueError`, the env unchanged). The next push drawn takes them; `push_probability`
    /// is drawn at reset, so it applies from the next episode.
    #[pyo3(signature = (**kw))]
    fn set_random_pushes(&mut self, py: Python<'_>, kw: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
        let k = kwargs::<RandomPushKwargs>(py, "set_random_pushes", kw, &[])?;
        let env = &mut self.env;
        catch_unwind(AssertUnwindSafe(|| env.set_random_pushes(&k))).map_err(internal)?.map_err(spec_error)
    }

    /// One control step with `action` (shape `(action_dim,)`, real, finite; clipped to [−1, 1]):
    /// `(observation, reward, terminated, truncated, info)`. The GIL is released during the step.
    fn step<'py>(&mut self, py: Python<'py>, action: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyTuple>> {
        let a = actions_arg(action, "action", &[self.env.action_dim()])?;
        if self.env.is_done() {
            return Err(PyRuntimeError::new_err("the episode has ended (terminated or truncated): call reset() before step()"));
        }
        let env = &mut self.env;
        let out = py.detach(|| catch_unwind(AssertUnwindSafe(|| env.step(&a)))).map_err(internal)?.map_err(PyValueError::new_err)?;
        let info = info_dict(py, &out, self.env.sim().time())?;
        PyTuple::new(py, [self.obs(py).into_any(), out.reward.into_pyobject(py)?.into_any(), PyBool::new(py, out.terminated).to_owned().into_any(), PyBool::new(py, out.truncated).to_owned().into_any(), info.into_any()])
    }

    /// The current observation (float32, clipped to the bounds).
    fn observation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        self.obs(py)
    }

    /// `{q, com, contacts, time}` of the simulated robot (for drawing it).
    fn render_state<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        render_state(py, &self.env, &mut self.data)
    }

    #[getter]
    fn observation_names(&self) -> Vec<String> {
        self.env.observation_names()
    }

    #[getter]
    fn observation_low<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, &self.low)
    }

    #[getter]
    fn observation_high<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, &self.high)
    }

    #[getter]
    fn action_dim(&self) -> usize {
        self.env.action_dim()
    }

    #[getter]
    fn observation_dim(&self) -> usize {
        self.low.len()
    }

    /// Control period (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.env.dt()
    }

    /// Simulator steps per control step.
    #[getter]
    fn substeps(&self) -> usize {
        self.env.config.substeps()
    }

    /// The full configuration (every key of `ENV_CONFIG_KEYS`).
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        config_dict(py, &self.env.config)
    }

    #[getter]
    fn actuated_joint_names(&self) -> Vec<String> {
        let m = self.env.sim().model();
        self.env.sim().actuated_dofs().iter().map(|&k| m.joints[m.dof_joint[k]].name.clone()).collect()
    }

    /// True after a step that terminated or truncated, until the next reset.
    #[getter]
    fn done(&self) -> bool {
        self.env.is_done()
    }

    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.env.sim().q())
    }

    #[getter]
    fn v<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.env.sim().v())
    }

    /// Simulated time of the episode (s).
    #[getter]
    fn time(&self) -> f64 {
        self.env.sim().time()
    }
}

// ---------------------------------------------------------------------------------------------------------
// VecEnvCore
// ---------------------------------------------------------------------------------------------------------

/// `num_envs` NAO environments stepped in parallel on `num_threads` threads (`None` or 0: all cores),
/// with next-step autoreset (the step after an episode ends resets that environment and returns its
/// first observation, reward 0, not terminated, not truncated, and an empty info dict).
///
/// `reset(seed=None, pushes=None)` seeds environment `i` with `seed + i`; `step(actions)` takes `(N,
/// action_dim)` and returns `(observations (N, obs_dim) float32, rewards (N,) float64, terminated (N,),
/// truncated (N,), infos)` with `infos` a list of per-environment dicts; `step(actions, env_ids)` steps only
/// those environments (EnvPool's `env_id`). `reset_done()` resets at once the
/// environments whose episode just ended (same-step autoreset, for Stable-Baselines3). The GIL is
/// released during `reset`, `step` and `reset_done`.
#[pyclass(module = "floatbase._floatbase", name = "VecEnvCore")]
pub struct VecEnvCore {
    vec: VecEnv,
    low: Vec<f32>,
    high: Vec<f32>,
    data: Data,
    threads_asked: usize,
}

impl VecEnvCore {
    /// The observations of environments `ids`, clipped to the space's bounds, one row each.
    fn observations_out<'py>(&self, py: Python<'py>, ids: impl ExactSizeIterator<Item = usize>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let (d, rows) = (self.low.len(), ids.len());
        let mut out = vec![0.0f32; rows * d];
        for (k, i) in ids.enumerate() {
            clip_into(&mut out[k * d..(k + 1) * d], self.vec.envs[i].observation(), &self.low, &self.high);
        }
        matrix_f32(py, &out, rows, d)
    }

    fn index(&self, i: i128) -> PyResult<usize> {
        let n = self.vec.len() as i128;
        if i < -n || i >= n {
            return Err(PyIndexError::new_err(format!("environment index {i} out of range for {n} environments")));
        }
        Ok(if i < 0 { (i + n) as usize } else { i as usize })
    }

    /// Environment `i`'s observation, clipped to the space's bounds.
    fn observation_of<'py>(&self, py: Python<'py>, i: usize) -> Bound<'py, PyArray1<f32>> {
        let mut o = vec![0.0f32; self.low.len()];
        clip_into(&mut o, self.vec.envs[i].observation(), &self.low, &self.high);
        PyArray1::from_vec(py, o)
    }
}

#[pymethods]
impl VecEnvCore {
    #[new]
    #[pyo3(signature = (config = None, num_envs = None, num_threads = None))]
    fn new(py: Python<'_>, config: Option<&Bound<'_, PyAny>>, num_envs: Option<&Bound<'_, PyAny>>, num_threads: Option<&Bound<'_, PyAny>>) -> PyResult<VecEnvCore> {
        let cfg = parse_config(py, "NaoVectorEnv", config)?;
        let n = match num_envs {
            Some(o) if !o.is_none() => integer_in(o, "num_envs", 1, 65536)? as usize,
            _ => 1,
        };
        let threads = match num_threads {
            Some(o) if !o.is_none() => integer_in(o, "num_threads", 0, 1024)? as usize,
            _ => 0,
        };
        let vec = py.detach(|| catch_unwind(AssertUnwindSafe(|| VecEnv::new(cfg, n, threads)))).map_err(internal)?.map_err(PyValueError::new_err)?;
        let (low, high) = observation_bounds(&vec.envs[0]);
        let data = Data::new(&vec.envs[0].sim().model());
        Ok(VecEnvCore { vec, low, high, data, threads_asked: threads })
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let me = slf.borrow();
        let cfg = config_dict(py, &me.vec.envs[0].config)?;
        let args = PyTuple::new(py, [cfg.into_any(), me.vec.len().into_pyobject(py)?.into_any(), me.threads_asked.into_pyobject(py)?.into_any()])?;
        PyTuple::new(py, [slf.get_type().into_any(), args.into_any()])
    }

    fn __repr__(&self) -> String {
        let c = &self.vec.envs[0].config;
        format!(
            "VecEnvCore(task='{}', base='{}', residual='{}', num_envs={}, num_threads={})",
            c.task.name(),
            c.base.name(),
            c.residual.name(),
            self.vec.len(),
            self.vec.threads()
        )
    }

    /// `NaoEnvCore.set_random_pushes` on every sub-environment (all or none).
    #[pyo3(signature = (**kw))]
    fn set_random_pushes(&mut self, py: Python<'_>, kw: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
        let k = kwargs::<RandomPushKwargs>(py, "set_random_pushes", kw, &[])?;
        let vec = &mut self.vec;
        catch_unwind(AssertUnwindSafe(|| vec.set_random_pushes(&k))).map_err(internal)?.map_err(spec_error)
    }

    fn __len__(&self) -> usize {
        self.vec.len()
    }

    /// Resets every environment (environment `i` seeded `seed + i` when `seed` is given) and returns the
    /// observations `(N, obs_dim)`; `pushes` replaces the random pushes of every environment's episode.
    #[pyo3(signature = (seed = None, pushes = None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<&Bound<'py, PyAny>>, pushes: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let seed = seed_arg(seed)?;
        let pushes = parse_pushes(pushes, &self.vec.envs[0])?;
        let vec = &mut self.vec;
        py.detach(|| {
            catch_unwind(AssertUnwindSafe(|| match pushes {
                None => vec.reset(seed),
                Some(p) => (0..vec.len()).try_for_each(|i| vec.reset_one(i, seed.map(|s| s.wrapping_add(i as u64)), Some(p.clone()))),
            }))
        })
        .map_err(internal)?
        .map_err(PyValueError::new_err)?;
        self.observations_out(py, 0..self.vec.len())
    }

    /// Resets environment `i` now (seeded when `seed` is given; `pushes` as in `reset`) and cancels its
    /// pending autoreset; returns its observation.
    #[pyo3(signature = (i, seed = None, pushes = None))]
    fn reset_one<'py>(&mut self, py: Python<'py>, #[pyo3(from_py_with = crate::args::i_integer)] i: i128, seed: Option<&Bound<'py, PyAny>>, pushes: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let i = self.index(i)?;
        let seed = seed_arg(seed)?;
        let pushes = parse_pushes(pushes, &self.vec.envs[0])?;
        let vec = &mut self.vec;
        guarded(|| vec.reset_one(i, seed, pushes))?;
        Ok(self.observation_of(py, i))
    }

    /// Keeps a copy of environment `i` as it is now (its whole state) and returns its handle (int).
    fn save(&mut self, #[pyo3(from_py_with = crate::args::i_integer)] i: i128) -> PyResult<usize> {
        let i = self.index(i)?;
        let vec = &mut self.vec;
        guarded(|| vec.save(i))
    }

    /// Puts saved copy `handle` into environment `i`, which then continues it exactly as the saved one
    /// would have; `pushes` (as in `reset`), when given, replaces the rest of its push schedule. Returns
    /// its observation.
    #[pyo3(signature = (handle, i, pushes = None))]
    fn restore<'py>(&mut self, py: Python<'py>, #[pyo3(from_py_with = crate::args::handle_integer)] handle: i128, #[pyo3(from_py_with = crate::args::i_integer)] i: i128, pushes: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let handle = usize::try_from(handle).map_err(|_| PyValueError::new_err(format!("handle must be one save() returned, got {handle}")))?;
        let i = self.index(i)?;
        let pushes = parse_pushes(pushes, &self.vec.envs[0])?;
        let vec = &mut self.vec;
        guarded(|| vec.restore(handle, i, pushes))?;
        Ok(self.observation_of(py, i))
    }

    /// Drops every saved copy.
    fn clear_saved(&mut self) {
        self.vec.clear_saved();
    }

    /// Resets now the environments whose episode ended at the last step (instead of at their next step)
    /// and returns their indices (int64 array).
    fn reset_done<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let vec = &mut self.vec;
        let done = py.detach(|| catch_unwind(AssertUnwindSafe(|| vec.reset_done()))).map_err(internal)?.map_err(PyValueError::new_err)?;
        Ok(PyArray1::from_vec(py, done.into_iter().map(|i| i as i64).collect()))
    }

    /// One step of every environment with its row of `actions` (`(N, action_dim)`, real, finite, clipped to
    /// [−1, 1]); an environment whose episode ended at the previous step is reset instead (its info is
    /// empty). Returns `(observations, rewards, terminated, truncated, infos)`. With `env_ids` (distinct
    /// indices, as EnvPool's `step(action, env_id)`), only those environments step, row `k` of `actions`
    /// (`(len(env_ids), action_dim)`) going to `env_ids[k]`; the others stay as they are, and the results
    /// are theirs, in `env_ids` order. An environment's trajectory is the same whichever others step.
    #[pyo3(signature = (actions, env_ids = None))]
    fn step<'py>(&mut self, py: Python<'py>, actions: &Bound<'py, PyAny>, env_ids: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyTuple>> {
        let n = self.vec.len();
        // `env_ids` as indices (negative ones from the end); their distinctness is the core's check.
        let ids: Option<Vec<usize>> = match env_ids {
            Some(o) if !o.is_none() => {
                let bad = || PyValueError::new_err("env_ids must be a sequence of environment indices (int)");
                if o.is_instance_of::<pyo3::types::PyString>() {
                    return Err(bad());
                }
                let mut ids = Vec::new();
                for item in o.try_iter().map_err(|_| bad())? {
                    let i = crate::args::integer(&item?, "env_ids").map_err(|_| bad())?; // (a bool is no index)
                    ids.push(self.index(i)?);
                }
                Some(ids)
            }
            _ => None,
        };
        let rows: Vec<usize> = ids.clone().unwrap_or_else(|| (0..n).collect());
        let a = actions_arg(actions, "actions", &[rows.len(), self.vec.envs[0].action_dim()])?;
        let pending = self.vec.pending_resets();
        let vec = &mut self.vec;
        let outs = py
            .detach(|| catch_unwind(AssertUnwindSafe(|| match &ids {
                None => vec.step(&a),
                Some(ids) => vec.step_some(ids, &a),
            })))
            .map_err(internal)?
            .map_err(PyValueError::new_err)?;
        let obs = self.observations_out(py, rows.iter().copied())?;
        let rewards: Vec<f64> = outs.iter().map(|o| o.reward).collect();
        let terminated: Vec<bool> = outs.iter().map(|o| o.terminated).collect();
        let truncated: Vec<bool> = outs.iter().map(|o| o.truncated).collect();
        let infos = PyList::empty(py);
        for (o, &i) in outs.iter().zip(&rows) {
            if pending[i] {
                infos.append(PyDict::new(py))?;
            } else {
                infos.append(info_dict(py, o, self.vec.envs[i].sim().time())?)?;
            }
        }
        PyTuple::new(
            py,
            [
                obs.into_any(),
                PyArray1::from_vec(py, rewards).into_any(),
                PyArray1::from_vec(py, terminated).into_any(),
                PyArray1::from_vec(py, truncated).into_any(),
                infos.into_any(),
            ],
        )
    }

    /// The current observations `(N, obs_dim)`.
    fn observations<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        self.observations_out(py, 0..self.vec.len())
    }

    /// Which environments reset at their next step (bool `(N,)`).
    fn pending_resets<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_vec(py, self.vec.pending_resets())
    }

    /// `{q, com, contacts, time}` of environment `i`'s simulated robot (for drawing it).
    fn render_state<'py>(&mut self, py: Python<'py>, #[pyo3(from_py_with = crate::args::i_integer)] i: i128) -> PyResult<Bound<'py, PyDict>> {
        let i = self.index(i)?;
        render_state(py, &self.vec.envs[i], &mut self.data)
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.vec.len()
    }

    #[getter]
    fn num_threads(&self) -> usize {
        self.vec.threads()
    }

    #[getter]
    fn observation_names(&self) -> Vec<String> {
        self.vec.envs[0].observation_names()
    }

    #[getter]
    fn observation_low<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, &self.low)
    }

    #[getter]
    fn observation_high<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, &self.high)
    }

    #[getter]
    fn action_dim(&self) -> usize {
        self.vec.envs[0].action_dim()
    }

    #[getter]
    fn observation_dim(&self) -> usize {
        self.low.len()
    }

    #[getter]
    fn dt(&self) -> f64 {
        self.vec.envs[0].dt()
    }

    #[getter]
    fn substeps(&self) -> usize {
        self.vec.envs[0].config.substeps()
    }

    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        config_dict(py, &self.vec.envs[0].config)
    }
}
