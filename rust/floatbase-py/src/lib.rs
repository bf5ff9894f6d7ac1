//! Thin Python bindings of the floatbase core (`floatbase._floatbase`).
//!
//! Every method validates its arguments before it calls the core (shapes, finiteness, unit quaternions,
//! frame names), so the core never sees an input it could panic on; each core call is additionally run
//! under `catch_unwind`, and a panic that still happens becomes a `RuntimeError`, never a crash.
//!
//! Per-call overhead is kept small: a C-contiguous, aligned float64 numpy array is read in place (no copy,
//! no borrow-tracking bookkeeping: the GIL is held for the whole call and no Python code runs while the
//! slice is alive); anything else is converted once with `numpy.array(x, dtype=float64)`. The GIL is not
//! released around the kernels: they take microseconds, less than releasing and re-taking it would cost.

use floatbase::algorithms::jacobian::ReferenceFrame;
use floatbase::algorithms::{aba, com, configuration, crba, frames, jacobian, kinematics, rnea};
use floatbase::model::{nao, urdf, JointKind};
use floatbase::spatial::SE3;
use floatbase::{Data, ModelError};
use nalgebra::DMatrix;
use numpy::npyffi::flags::{NPY_ARRAY_ALIGNED, NPY_ARRAY_C_CONTIGUOUS};
use numpy::{
    PyArray1, PyArray2, PyArray3, PyArrayDescrMethods, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyFileNotFoundError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyString, PyTuple};
use std::collections::HashMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

mod args;
mod control;
mod envs;
mod sim;

// ---------------------------------------------------------------------------------------------------------
// Argument conversion and validation
// ---------------------------------------------------------------------------------------------------------

/// A 1-D float64 array whose data can be read in place as `&[f64]`.
struct Vector<'py>(Bound<'py, PyArray1<f64>>);

impl Vector<'_> {
    #[inline]
    fn slice(&self) -> &[f64] {
        let n = self.0.len();
        if n == 0 {
            return &[];
        }
        // SAFETY: `vector` only builds a `Vector` from an aligned, C-contiguous float64 array of length
        // `n`; the GIL is held while the slice lives and no Python code runs in between, so nothing can
        // resize, free or write the buffer meanwhile.
        unsafe { std::slice::from_raw_parts(self.0.data() as *const f64, n) }
    }
}

#[inline]
fn behaved(a: &Bound<'_, PyArray1<f64>>) -> bool {
    // SAFETY: `a` is a live numpy array.
    let fl = unsafe { (*a.as_array_ptr()).flags };
    fl & (NPY_ARRAY_C_CONTIGUOUS | NPY_ARRAY_ALIGNED)
        == (NPY_ARRAY_C_CONTIGUOUS | NPY_ARRAY_ALIGNED)
}

fn shape_str(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// A number formatted for a message (the core's specs format theirs the same way).
use floatbase::spec::num;

static NP_ARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
static NP_FLOAT64: PyOnceLock<Py<PyAny>> = PyOnceLock::new();

/// `obj` as a 1-D float64 array of length `n`, read in place when it already is one, converted otherwise.
/// Errors name the argument: `"q must have shape (33,), got (32,)"`, `"v contains NaN or inf"`.
fn vector<'py>(obj: &Bound<'py, PyAny>, name: &str, n: usize) -> PyResult<Vector<'py>> {
    let arr = match obj.cast::<PyArray1<f64>>() {
        Ok(a) if behaved(a) => a.clone(),
        _ => {
            let py = obj.py();
            if let Ok(u) = obj.cast::<PyUntypedArray>() {
                let dt = u.dtype();
                if dt.kind() == b'c' {
                    return Err(PyValueError::new_err(format!(
                        "{name} must be real, got a {dt} array"
                    )));
                }
            }
            let array = NP_ARRAY.import(py, "numpy", "array")?;
            let f64_ = NP_FLOAT64.import(py, "numpy", "float64")?;
            let conv = array.call1((obj, f64_)).map_err(|e| {
                PyValueError::new_err(format!("{name} must be an array of float64 numbers: {e}"))
            })?;
            match conv.cast_into::<PyArray1<f64>>() {
                Ok(a) if behaved(&a) => a,
                Ok(a) => {
                    // Cannot happen (numpy.array copies into a fresh C-ordered array), but be safe.
                    return Err(PyValueError::new_err(format!(
                        "{name}: could not make a contiguous float64 copy of shape ({},)",
                        a.len()
                    )));
                }
                Err(e) => {
                    let any = e.into_inner();
                    let shape = any
                        .cast::<PyUntypedArray>()
                        .map(|u| shape_str(u.shape()))
                        .unwrap_or_else(|_| "?".into());
                    return Err(PyValueError::new_err(format!(
                        "{name} must have shape ({n},), got {shape}"
                    )));
                }
            }
        }
    };
    if arr.len() != n {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape ({n},), got ({},)",
            arr.len()
        )));
    }
    let v = Vector(arr);
    if !v.slice().iter().all(|x| x.is_finite()) {
        return Err(PyValueError::new_err(format!("{name} contains NaN or inf")));
    }
    Ok(v)
}

fn finite_scalar(x: f64, name: &str) -> PyResult<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(PyValueError::new_err(format!(
            "{name} must be finite, got {x}"
        )))
    }
}

/// The reference frame of a Jacobian or drift, from its Python name.
fn reference_frame(s: &str) -> PyResult<ReferenceFrame> {
    if s.eq_ignore_ascii_case("local_world_aligned") {
        Ok(ReferenceFrame::LocalWorldAligned)
    } else if s.eq_ignore_ascii_case("world") {
        Ok(ReferenceFrame::World)
    } else if s.eq_ignore_ascii_case("local") {
        Ok(ReferenceFrame::Local)
    } else {
        Err(PyValueError::new_err(format!(
            "reference must be 'world', 'local' or 'local_world_aligned', got '{s}'"
        )))
    }
}

/// A coordinate block of `q` that must have unit norm: the base quaternion, or `(cos θ, sin θ)` of a
/// continuous joint.
#[derive(Clone, Debug)]
struct UnitBlock {
    start: usize,
    len: usize,
    what: String,
}

fn unit_blocks(model: &floatbase::Model) -> Vec<UnitBlock> {
    let mut out = Vec::new();
    for j in model.joints.iter() {
        match j.kind {
            JointKind::FreeFlyer => {
                let s = j.idx_q + 3;
                let what = if j.idx_q == 0 {
                    "the base quaternion".to_string()
                } else {
                    format!("the quaternion of joint '{}'", j.name)
                };
                out.push(UnitBlock {
                    start: s,
                    len: 4,
                    what: format!("{what} q[{s}:{}]", s + 4),
                });
            }
            JointKind::RevoluteUnbounded(_) => {
                let s = j.idx_q;
                out.push(UnitBlock {
                    start: s,
                    len: 2,
                    what: format!(
                        "(cos, sin) of the continuous joint '{}' q[{s}:{}]",
                        j.name,
                        s + 2
                    ),
                });
            }
            _ => {}
        }
    }
    out
}

/// The tolerance on the norm of quaternions and `(cos, sin)` pairs in `q`.
const UNIT_TOL: f64 = 1e-6;

static RANDOM_CALLS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// A model error as a `ValueError`, naming `source` (the file) unless the message already does.
fn model_error(e: ModelError, source: Option<&str>) -> PyErr {
    let msg = e.to_string();
    match source {
        Some(s) if !msg.contains(s) => PyValueError::new_err(format!("{s}: {msg}")),
        _ => PyValueError::new_err(msg),
    }
}

fn panic_message(p: Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

// ---------------------------------------------------------------------------------------------------------
// Output arrays
// ---------------------------------------------------------------------------------------------------------

/// A C-ordered (rows × cols) numpy array from a column-major nalgebra matrix.
fn matrix_out<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    let (r, c) = m.shape();
    // SAFETY: every element of the fresh array is written below before it is handed to Python.
    unsafe {
        let out = PyArray2::<f64>::new(py, [r, c], false);
        let dst = std::slice::from_raw_parts_mut(out.data(), r * c);
        let src = m.as_slice();
        // Contiguous writes, row by row.
        for (i, row) in dst.chunks_exact_mut(c).enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = *src.get_unchecked(j * r + i);
            }
        }
        out
    }
}

/// A symmetric matrix: its column-major buffer is also its row-major one.
fn symmetric_out<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    let (r, c) = m.shape();
    // SAFETY: the fresh array is filled entirely by the copy.
    unsafe {
        let out = PyArray2::<f64>::new(py, [r, c], false);
        std::ptr::copy_nonoverlapping(m.as_slice().as_ptr(), out.data(), r * c);
        out
    }
}

fn write_homogeneous(dst: &mut [f64], m: &SE3) {
    let h = m.to_homogeneous();
    for i in 0..4 {
        dst[4 * i..4 * i + 4].copy_from_slice(&h[i]);
    }
}

fn homogeneous_out<'py>(py: Python<'py>, m: &SE3) -> Bound<'py, PyArray2<f64>> {
    // SAFETY: all 16 elements are written.
    unsafe {
        let out = PyArray2::<f64>::new(py, [4, 4], false);
        write_homogeneous(std::slice::from_raw_parts_mut(out.data(), 16), m);
        out
    }
}

// ---------------------------------------------------------------------------------------------------------
// Model
// ---------------------------------------------------------------------------------------------------------

/// Where a model came from, so that it can be pickled (and rebuilt in another process).
#[derive(Clone, Debug)]
enum Source {
    /// `Model.nao(shared_hip_yaw_pitch=...)`.
    Nao(bool),
    /// A URDF and the declarations made on it since (replayed when unpickled).
    Urdf { xml: String, floating_base: bool, declared: Vec<Declared> },
}

/// A declaration made from Python on a URDF model (`declare_imu`, `declare_force_pads`, ...).
#[derive(Clone, Debug)]
enum Declared {
    Imu(String, String, String),
    ForcePads(String, String, [String; 4]),
    Standing(Vec<f64>),
    Nao,
    Coupling(String, String, f64, f64),
}

/// A robot model with its scratch data: Pinocchio's `Model` and `Data` in one object.
///
/// Conventions are Pinocchio's: `q = [x y z qx qy qz qw, joints]`, `v = [base linear, base angular (both
/// in the base frame), joint rates]`, 6-D quantities ordered `[linear; angular]`, joints in the URDF's
/// depth-first order. All arrays are numpy float64.
#[pyclass(module = "floatbase._floatbase", name = "Model")]
struct Model {
    model: floatbase::Model,
    data: Data,
    frame_index: HashMap<String, usize>,
    units: Vec<UnitBlock>,
    source: Source,
}

impl Model {
    fn record(&mut self, d: Declared) {
        match &mut self.source {
            Source::Urdf { declared, .. } => declared.push(d),
            // The built-in NAO rebuilds as Model.nao(): keep what was declared on it by turning it into its
            // URDF with the NAO's declarations and this one.
            Source::Nao(shared) => {
                let mut declared = vec![Declared::Nao];
                if *shared {
                    declared.push(Declared::Coupling("LHipYawPitch".into(), "RHipYawPitch".into(), 1.0, 0.0));
                }
                declared.push(d);
                self.source = Source::Urdf { xml: nao::NAO_URDF.to_string(), floating_base: true, declared }
            }
        }
    }

    fn build(model: floatbase::Model, source: Source) -> Model {
        let data = Data::new(&model);
        let mut frame_index = HashMap::with_capacity(model.frames.len());
        for (i, f) in model.frames.iter().enumerate() {
            // The first frame of a name wins, as in `Model::frame_id` and Pinocchio's `getFrameId`.
            frame_index.entry(f.name.clone()).or_insert(i);
        }
        let units = unit_blocks(&model);
        Model {
            model,
            data,
            frame_index,
            units,
            source,
        }
    }

    /// `q` read and checked: shape `(nq,)`, finite, unit quaternions and `(cos, sin)` pairs.
    fn config<'py>(&self, obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Vector<'py>> {
        let q = vector(obj, name, self.model.nq)?;
        let s = q.slice();
        for b in &self.units {
            let n2: f64 = s[b.start..b.start + b.len].iter().map(|x| x * x).sum();
            let n = n2.sqrt();
            if n.is_nan() || (n - 1.0).abs() > UNIT_TOL {
                return Err(PyValueError::new_err(format!(
                    "{name}: {} must have unit norm, got {}",
                    b.what,
                    num(n)
                )));
            }
        }
        Ok(q)
    }

    fn tangent<'py>(&self, obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Vector<'py>> {
        vector(obj, name, self.model.nv)
    }

    fn frame(&self, frame: &Bound<'_, PyAny>) -> PyResult<usize> {
        if let Ok(s) = frame.cast::<PyString>() {
            let s = s.to_str()?;
            return self
                .frame_index
                .get(s)
                .copied()
                .ok_or_else(|| PyValueError::new_err(format!("unknown frame '{s}'")));
        }
        if frame.is_instance_of::<PyBool>() {
            return Err(PyValueError::new_err("a frame is a name or an index, got a bool"));
        }
        if let Ok(i) = frame.extract::<i64>() {
            let n = self.model.frames.len();
            if i >= 0 && (i as usize) < n {
                return Ok(i as usize);
            }
            return Err(PyValueError::new_err(format!(
                "unknown frame {i}: frame indices are 0..{n}"
            )));
        }
        Err(PyValueError::new_err(format!(
            "frame must be a frame name (str) or index (int), got {}",
            frame.get_type().name()?
        )))
    }

    /// Runs a core call, turning a panic into a `RuntimeError` (and renewing the scratch data).
    #[inline]
    fn guarded<T>(&mut self, f: impl FnOnce(&floatbase::Model, &mut Data) -> T) -> PyResult<T> {
        let (m, d) = (&self.model, &mut self.data);
        match catch_unwind(AssertUnwindSafe(|| f(m, d))) {
            Ok(t) => Ok(t),
            Err(p) => {
                self.data = Data::new(&self.model);
                Err(PyRuntimeError::new_err(format!(
                    "floatbase internal error (please report): {}",
                    panic_message(p)
                )))
            }
        }
    }
}

#[pymethods]
impl Model {
    /// The built-in NAO H25 V5 (26 joints) with a free-flyer base. As on the robot, `LHipYawPitch` and
    /// `RHipYawPitch` are one motor (a declared coupling: 25 actuators); `shared_hip_yaw_pitch=False`
    /// keeps them independent (26 actuators), as the URDF alone describes them.
    #[staticmethod]
    #[pyo3(signature = (*, shared_hip_yaw_pitch = true))]
    fn nao(#[pyo3(from_py_with = crate::args::shared_hip_yaw_pitch_bool)] shared_hip_yaw_pitch: bool) -> PyResult<Model> {
        let m = catch_unwind(|| nao::nao_with(shared_hip_yaw_pitch)).map_err(|p| {
            PyRuntimeError::new_err(format!("floatbase internal error: {}", panic_message(p)))
        })?;
        Ok(Model::build(m, Source::Nao(shared_hip_yaw_pitch)))
    }

    /// Pickling's constructor of the built-in NAO.
    #[staticmethod]
    fn _nao(shared_hip_yaw_pitch: bool) -> PyResult<Model> {
        Model::nao(shared_hip_yaw_pitch)
    }

    /// Loads a URDF file; `floating_base=True` puts a free flyer at the root.
    #[staticmethod]
    #[pyo3(signature = (path, floating_base = true))]
    fn from_urdf(py: Python<'_>, path: PathBuf, #[pyo3(from_py_with = crate::args::floating_base_bool)] floating_base: bool) -> PyResult<Model> {
        let shown = path.display().to_string();
        let xml = match std::fs::read_to_string(&path) {
            Ok(x) => x,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(PyFileNotFoundError::new_err((
                    2,
                    "URDF file not found",
                    shown,
                )));
            }
            Err(e) => {
                return Err(PyValueError::new_err(format!(
                    "{shown}: cannot read the URDF file: {e}"
                )))
            }
        };
        let model = py
            .detach(|| catch_unwind(AssertUnwindSafe(|| urdf::load_urdf(&path, floating_base))))
            .map_err(|p| {
                PyRuntimeError::new_err(format!(
                    "{shown}: floatbase internal error: {}",
                    panic_message(p)
                ))
            })?
            .map_err(|e| model_error(e, Some(&shown)))?;
        Ok(Model::build(model, Source::Urdf { xml, floating_base, declared: Vec::new() }))
    }

    /// Parses URDF text; `floating_base=True` puts a free flyer at the root.
    #[staticmethod]
    #[pyo3(signature = (xml, floating_base = true))]
    fn from_urdf_string(py: Python<'_>, xml: String, #[pyo3(from_py_with = crate::args::floating_base_bool)] floating_base: bool) -> PyResult<Model> {
        let model = py
            .detach(|| catch_unwind(AssertUnwindSafe(|| urdf::parse_urdf(&xml, floating_base))))
            .map_err(|p| {
                PyRuntimeError::new_err(format!("floatbase internal error: {}", panic_message(p)))
            })?
            .map_err(|e| model_error(e, None))?;
        Ok(Model::build(model, Source::Urdf { xml, floating_base, declared: Vec::new() }))
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let cls = py.get_type::<Model>();
        match &self.source {
            Source::Nao(shared) => (cls.getattr("_nao")?, (*shared,)).into_pyobject(py),
            Source::Urdf { xml, floating_base, declared } => {
                let items = pyo3::types::PyList::empty(py);
                for d in declared {
                    let t = match d {
                        Declared::Imu(n, g, a) => ("imu", n.as_str(), g.as_str(), a.as_str()).into_pyobject(py)?.into_any(),
                        Declared::ForcePads(n, g, f) => ("force_pads", n.as_str(), g.as_str(), f.to_vec()).into_pyobject(py)?.into_any(),
                        Declared::Standing(q) => ("standing", q.clone()).into_pyobject(py)?.into_any(),
                        Declared::Nao => ("nao",).into_pyobject(py)?.into_any(),
                        Declared::Coupling(p, s, m, o) => ("coupling", p.as_str(), s.as_str(), *m, *o).into_pyobject(py)?.into_any(),
                    };
                    items.append(t)?;
                }
                (cls.getattr("_rebuild")?, (xml.as_str(), *floating_base, items)).into_pyobject(py)
            }
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "floatbase.Model(name='{}', nq={}, nv={}, joints={}, frames={}, mass={} kg, floating_base={})",
            self.model.name,
            self.model.nq,
            self.model.nv,
            self.model.njoints() - 1,
            self.model.frames.len(),
            num(self.model.total_mass()),
            if self.model.has_floating_base() { "True" } else { "False" }
        )
    }

    /// Size of the configuration vector `q`.
    #[getter]
    fn nq(&self) -> usize {
        self.model.nq
    }
    /// Size of the velocity vector `v`.
    #[getter]
    fn nv(&self) -> usize {
        self.model.nv
    }
    /// The robot's name (the URDF's `<robot name>`).
    #[getter]
    fn name(&self) -> &str {
        &self.model.name
    }
    /// Names of the joints with degrees of freedom, in `q` order (Pinocchio's `model.names[1:]`).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joint_names()
    }
    /// Names of all frames (joints, links, fixed joints, operational frames), by frame index.
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.model.frame_names()
    }
    /// Total mass in kg.
    #[getter]
    fn total_mass(&self) -> f64 {
        self.model.total_mass()
    }
    /// Whether the root is a free flyer.
    #[getter]
    fn has_floating_base(&self) -> bool {
        self.model.has_floating_base()
    }
    /// Gravity in the world frame, (3,).
    #[getter]
    fn gravity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.model.gravity.as_slice())
    }
    /// Lower position limits, (nq,) (`-inf` where unbounded).
    #[getter]
    fn lower_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.model.lower_limit)
    }
    /// Upper position limits, (nq,).
    #[getter]
    fn upper_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.model.upper_limit)
    }
    /// Velocity limits, (nv,).
    #[getter]
    fn velocity_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.model.velocity_limit)
    }
    /// Effort (torque or force) limits, (nv,).
    #[getter]
    fn effort_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.model.effort_limit)
    }

    /// Index of a frame by name.
    fn frame_id(&self, name: &str) -> PyResult<usize> {
        self.frame_index
            .get(name)
            .copied()
            .ok_or_else(|| PyValueError::new_err(format!("unknown frame '{name}'")))
    }

    /// The neutral configuration, (nq,): base at the origin, identity orientation, joints at zero.
    fn neutral<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.model.neutral())
    }

    /// A random configuration, (nq,): bounded joints uniform within their limits, unbounded ones in
    /// [-pi, pi] (prismatic: [-1, 1] m), the base position in [-1, 1]^3 and a uniform orientation.
    /// `seed` (an int) makes it reproducible; without it each call draws anew.
    #[pyo3(signature = (seed = None))]
    fn random_configuration<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let seed = seed.filter(|s| !s.is_none()).map(crate::args::seed).transpose()?;
        let mut state = match seed {
            Some(s) => s,
            None => {
                let t = std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map(|d| d.as_nanos() as u64)
                    .unwrap_or(0);
                let c = RANDOM_CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                t ^ c.wrapping_mul(0xD1B5_4A32_D192_ED03)
            }
        };
        // SplitMix64, top 53 bits as a float in [0, 1).
        let mut rand01 = move || {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64
        };
        let out = PyArray1::<f64>::zeros(py, self.model.nq, false);
        // SAFETY: a fresh array of ours, not yet shared with Python code.
        let dst = unsafe { out.as_slice_mut()? };
        self.guarded(|m, _| configuration::random_configuration(m, &mut rand01, dst))?;
        Ok(out)
    }

    /// Inverse dynamics (RNEA): the joint torques `tau = M(q) a + C(q, v) v + g(q)`, (nv,).
    fn rnea<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        a: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, v, a) = (
            self.config(q, "q")?,
            self.tangent(v, "v")?,
            self.tangent(a, "a")?,
        );
        self.guarded(|m, d| rnea::rnea(m, d, q.slice(), v.slice(), a.slice()))?;
        Ok(PyArray1::from_slice(py, &self.data.tau))
    }

    /// Nonlinear effects `h = C(q, v) v + g(q)`, (nv,).
    fn nle<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, v) = (self.config(q, "q")?, self.tangent(v, "v")?);
        self.guarded(|m, d| rnea::nonlinear_effects(m, d, q.slice(), v.slice()))?;
        Ok(PyArray1::from_slice(py, &self.data.tau))
    }

    /// The joint-space mass matrix `M(q)` (CRBA), (nv, nv), symmetric.
    fn crba<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.config(q, "q")?;
        self.guarded(|m, d| crba::crba(m, d, q.slice()))?;
        Ok(symmetric_out(py, &self.data.mass_matrix))
    }

    /// Forward dynamics (ABA): the accelerations `a = M(q)⁻¹ (tau − h(q, v))`, (nv,).
    fn aba<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, v, tau) = (
            self.config(q, "q")?,
            self.tangent(v, "v")?,
            self.tangent(tau, "tau")?,
        );
        self.guarded(|m, d| aba::aba(m, d, q.slice(), v.slice(), tau.slice()))?;
        Ok(PyArray1::from_slice(py, &self.data.ddq))
    }

    /// Centre of mass in the world frame, (3,).
    fn com<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.config(q, "q")?;
        let c = self.guarded(|m, d| com::center_of_mass(m, d, q.slice()))?;
        Ok(PyArray1::from_slice(py, c.as_slice()))
    }

    /// Jacobian of the centre of mass (world frame), (3, nv).
    fn com_jacobian<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.config(q, "q")?;
        self.guarded(|m, d| com::com_jacobian(m, d, q.slice()))?;
        Ok(matrix_out(py, &self.data.com_jacobian))
    }

    /// Pose of a frame (name or index) in the world, as a 4x4 homogeneous matrix.
    fn frame_placement<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.config(q, "q")?;
        let fid = self.frame(frame)?;
        let m = self.guarded(|m, d| frames::frame_placement(m, d, q.slice(), fid))?;
        Ok(homogeneous_out(py, &m))
    }

    /// Poses of all frames in the world (forward kinematics), (nframes, 4, 4), in `frame_names` order.
    fn frame_placements<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let q = self.config(q, "q")?;
        self.guarded(|m, d| {
            kinematics::forward_kinematics(m, d, q.slice());
            frames::update_frame_placements(m, d);
        })?;
        let nf = self.data.o_m_f.len();
        // SAFETY: all nf * 16 elements are written.
        unsafe {
            let out = PyArray3::<f64>::new(py, [nf, 4, 4], false);
            let dst = std::slice::from_raw_parts_mut(out.data(), nf * 16);
            for (k, m) in self.data.o_m_f.iter().enumerate() {
                write_homogeneous(&mut dst[16 * k..16 * k + 16], m);
            }
            Ok(out)
        }
    }

    /// Jacobian of a frame, (6, nv), `[linear; angular]`, in `reference` = "local_world_aligned"
    /// (frame origin, world axes), "local" (frame origin and axes) or "world" (world origin and axes).
    #[pyo3(signature = (q, frame, reference = "local_world_aligned"))]
    fn frame_jacobian<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: &Bound<'py, PyAny>,
        reference: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.config(q, "q")?;
        let fid = self.frame(frame)?;
        let rf = reference_frame(reference)?;
        self.guarded(|m, d| jacobian::frame_jacobian(m, d, q.slice(), fid, rf))?;
        Ok(matrix_out(py, &self.data.jacobian))
    }

    /// The acceleration drift `J̇(q, v) v` of a frame, (6,), in `reference` (as `frame_jacobian`): the
    /// frame's spatial acceleration at zero joint acceleration (for "local_world_aligned", the classical
    /// acceleration of the frame origin, as Pinocchio's `getFrameClassicalAcceleration`).
    #[pyo3(signature = (q, v, frame, reference = "local_world_aligned"))]
    fn frame_jacobian_drift<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        frame: &Bound<'py, PyAny>,
        reference: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, v) = (self.config(q, "q")?, self.tangent(v, "v")?);
        let fid = self.frame(frame)?;
        let rf = reference_frame(reference)?;
        let a = self
            .guarded(|m, d| jacobian::frame_jacobian_drift(m, d, q.slice(), v.slice(), fid, rf))?;
        Ok(PyArray1::from_slice(py, a.to_vec6().as_slice()))
    }

    /// `q ⊕ v·dt` on the configuration manifold (the base moves along the twist `v` in its own frame), (nq,).
    #[pyo3(signature = (q, v, dt = 1.0))]
    fn integrate<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::args::dt_number)] dt: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, v) = (self.config(q, "q")?, self.tangent(v, "v")?);
        let dt = finite_scalar(dt, "dt")?;
        let out = PyArray1::<f64>::zeros(py, self.model.nq, false);
        // SAFETY: a fresh array of ours, not yet shared with Python code.
        let dst = unsafe { out.as_slice_mut()? };
        self.guarded(|m, _| configuration::integrate(m, q.slice(), v.slice(), dt, dst))?;
        Ok(out)
    }

    /// `q1 ⊖ q0`: the velocity that `integrate` takes from `q0` to `q1` in unit time, (nv,).
    fn difference<'py>(
        &mut self,
        py: Python<'py>,
        q0: &Bound<'py, PyAny>,
        q1: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q0, q1) = (self.config(q0, "q0")?, self.config(q1, "q1")?);
        let out = PyArray1::<f64>::zeros(py, self.model.nv, false);
        // SAFETY: a fresh array of ours, not yet shared with Python code.
        let dst = unsafe { out.as_slice_mut()? };
        self.guarded(|m, _| configuration::difference(m, q0.slice(), q1.slice(), dst))?;
        Ok(out)
    }

    /// Unpickles a URDF model and replays its declarations.
    #[staticmethod]
    fn _rebuild(py: Python<'_>, xml: String, floating_base: bool, declared: &Bound<'_, pyo3::types::PyList>) -> PyResult<Model> {
        let mut m = Model::from_urdf_string(py, xml, floating_base)?;
        for d in declared.iter() {
            let kind: String = d.get_item(0)?.extract()?;
            match kind.as_str() {
                "imu" => m.declare_imu(d.get_item(2)?.extract()?, d.get_item(3)?.extract()?, d.get_item(1)?.extract()?)?,
                "force_pads" => m.declare_force_pads(d.get_item(2)?.extract()?, d.get_item(3)?.extract()?, d.get_item(1)?.extract()?)?,
                "standing" => {
                    let q: Vec<f64> = d.get_item(1)?.extract()?;
                    m.declare_standing(&numpy::PyArray1::from_vec(py, q).into_any())?
                }
                "coupling" => m.declare_coupling(d.get_item(1)?.extract()?, d.get_item(2)?.extract()?, d.get_item(3)?.extract()?, d.get_item(4)?.extract()?)?,
                _ => m.declare_nao_sensors()?,
            }
        }
        Ok(m)
    }

    /// Declares the model's inertial unit at two of its frames (what `Sim.imu()` reads); replaces any.
    #[pyo3(signature = (gyro_frame, accelerometer_frame, name = "imu".to_string()))]
    fn declare_imu(&mut self, gyro_frame: String, accelerometer_frame: String, name: String) -> PyResult<()> {
        self.model.declare_imu(&name, &gyro_frame, &accelerometer_frame).map_err(|e| model_error(e, None))?;
        self.record(Declared::Imu(name, gyro_frame, accelerometer_frame));
        Ok(())
    }

    /// Declares four force-sensitive pads (frames FL, FR, RL, RR) under the collision shape `geometry`
    /// (what `Sim.fsr()` reads, pads in declaration order).
    #[pyo3(signature = (geometry, frames, name = None))]
    fn declare_force_pads(&mut self, geometry: String, frames: Vec<String>, name: Option<String>) -> PyResult<()> {
        let f: [String; 4] = frames.try_into().map_err(|f: Vec<String>| PyValueError::new_err(format!("frames must name 4 frames (FL, FR, RL, RR), got {}", f.len())))?;
        let name = name.unwrap_or_else(|| geometry.clone());
        self.model.declare_force_pads(&name, &geometry, [&f[0], &f[1], &f[2], &f[3]]).map_err(|e| model_error(e, None))?;
        self.record(Declared::ForcePads(name, geometry, f));
        Ok(())
    }

    /// Declares the configuration `Sim.reset()` lowers onto the ground (default: the neutral one).
    fn declare_standing(&mut self, q: &Bound<'_, PyAny>) -> PyResult<()> {
        let q = self.config(q, "q")?.slice().to_vec();
        self.model.declare_standing(&q).map_err(|e| model_error(e, None))?;
        self.record(Declared::Standing(q));
        Ok(())
    }

    /// Couples joint `secondary` to joint `primary`, `q_s = multiplier · q_p + offset`: one motor drives
    /// both (the simulator holds the equality exactly, the controllers keep it, the pair has one
    /// actuator, on the primary).
    #[pyo3(signature = (primary, secondary, multiplier = 1.0, offset = 0.0))]
    fn declare_coupling(&mut self, primary: String, secondary: String, #[pyo3(from_py_with = crate::args::multiplier_number)] multiplier: f64, #[pyo3(from_py_with = crate::args::offset_number)] offset: f64) -> PyResult<()> {
        self.model.declare_coupling(&primary, &secondary, multiplier, offset).map_err(|e| model_error(e, None))?;
        self.record(Declared::Coupling(primary, secondary, multiplier, offset));
        Ok(())
    }

    /// The declared couplings, `[(primary, secondary, multiplier, offset)]` by joint name.
    #[getter]
    fn couplings(&self) -> Vec<(String, String, f64, f64)> {
        let m = &self.model;
        m.declarations.couplings.iter().map(|c| (m.joints[c.primary].name.clone(), m.joints[c.secondary].name.clone(), c.multiplier, c.offset)).collect()
    }

    /// Number of actuators: the coordinates but a free flyer's six and the couplings' secondaries.
    #[getter]
    fn nu(&self) -> usize {
        self.model.nu()
    }

    /// Names of the actuated joints (one per actuator, the couplings' primaries standing for their pair).
    #[getter]
    fn actuated_joint_names(&self) -> Vec<String> {
        let m = &self.model;
        m.actuated_dofs().iter().map(|&k| m.joints[m.dof_joint[k]].name.clone()).collect()
    }

    /// Declares the NAO's IMU, foot force sensors and standing posture on a model loaded from a NAO URDF
    /// (`Model.nao()` has them already).
    fn declare_nao_sensors(&mut self) -> PyResult<()> {
        nao::declare_nao_sensors(&mut self.model).map_err(|e| model_error(e, None))?;
        self.record(Declared::Nao);
        Ok(())
    }

    /// What the model declares: `{"imu": {name, gyro_frame, accelerometer_frame} or None, "force_pads":
    /// [{name, geometry, frames}], "standing": (nq,) or None}`, by name.
    #[getter]
    fn sensors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let m = &self.model;
        let d = pyo3::types::PyDict::new(py);
        let imu = match &m.declarations.imu {
            None => py.None().into_bound(py),
            Some(i) => {
                let x = pyo3::types::PyDict::new(py);
                x.set_item("name", &i.name)?;
                x.set_item("gyro_frame", &m.frames[i.gyro_frame].name)?;
                x.set_item("accelerometer_frame", &m.frames[i.accelerometer_frame].name)?;
                x.into_any()
            }
        };
        d.set_item("imu", imu)?;
        let pads = pyo3::types::PyList::empty(py);
        for p in &m.declarations.force_pads {
            let x = pyo3::types::PyDict::new(py);
            x.set_item("name", &p.name)?;
            x.set_item("geometry", &m.geometries[p.geometry].name)?;
            x.set_item("frames", p.frames.iter().map(|&f| m.frames[f].name.clone()).collect::<Vec<_>>())?;
            pads.append(x)?;
        }
        d.set_item("force_pads", pads)?;
        match &m.declarations.standing {
            None => d.set_item("standing", py.None())?,
            Some(q) => d.set_item("standing", numpy::PyArray1::from_slice(py, q))?,
        }
        Ok(d)
    }

    /// The collision shapes: `[{name, shape, size, joint, placement}]` (see `control.rs`).
    #[getter]
    fn geometries<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyList>> {
        control::geometries(py, self)
    }

    /// World poses of the collision shapes at `q`, (ngeometries, 4, 4), in `geometries` order.
    fn geometry_placements<'py>(&mut self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        control::geometry_placements(py, self, q)
    }
}

/// The text of the built-in NAO URDF (the same model as `Model.nao()`).
#[pyfunction]
fn nao_urdf() -> &'static str {
    nao::NAO_URDF
}

#[pymodule]
fn _floatbase(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Model>()?;
    m.add_class::<sim::Sim>()?;
    m.add_class::<sim::SimState>()?;
    m.add("SimulationDiverged", m.py().get_type::<sim::SimulationDiverged>())?;
    m.add_function(wrap_pyfunction!(nao_urdf, m)?)?;
    control::register(m)?;
    envs::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
