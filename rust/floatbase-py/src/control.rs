//! The controllers' and tasks' bindings (issue 4), in the style of `Model` and `Sim`: every argument is
//! validated before the core sees it (a `ValueError` naming it; the gains and task parameters by the
//! core's `BalanceGainsKwargs` / `BalanceTaskKwargs` specs), every core call runs under `catch_unwind`,
//! numpy in and out.
//!
//! - `OperationalSpace`: Khatib's operational space control of one frame (`Λ`, `μ`, `p`, `J̄`, the law).
//! - `qr_law`, `force_law`, `project_consistent`, `contact_jacobian`, `contact_drift`: floating-base
//!   inverse dynamics from `(q, v)`, with `M`, `h`, `J_c`, `J̇_c v` computed inside from the model.
//! - `CogIk`, `BalanceController`, `BalanceTask`: COG inverse kinematics, the balance controller
//!   (COG IK + joint PD + QR law) and SL's balance task phase machine.
//! - `run_balance_task`, `push_survives`, `largest_survived_impulse`: whole simulated runs, with the GIL
//!   released (they take from tenths of a second to seconds).
//! - `Model.geometries` / `Model.geometry_placements(q)` (through `lib.rs`): the collision shapes and
//!   their world poses, for drawing the robot.

use crate::args::{boolean, err, internal, kwargs, kwargs_dict, non_negative, real, spec_error, string, type_name, unexpected_keyword};
use super::sim::{options_from_dict, Sim};
use super::{homogeneous_out, matrix_out, num, vector, write_homogeneous, Model};
use floatbase::algorithms::{compute_all_terms, forward_kinematics};
use floatbase::control::osc::{OperationalSpace as CoreOsc, TaskGains, TaskTarget};
use floatbase::control::{self as ctl, BalanceGains, BalanceTargets, ContactSet, FrameRow, JointRow};
use floatbase::model::{JointKind, Shape};
use floatbase::sim::SimOptions;
use floatbase::spatial::{Mat3, Vec3, Vec6, SE3};
use floatbase::tasks::{self as tasks, BalanceGainsKwargs, BalanceTaskKwargs, BalanceTaskParams, Phase, PushTrial, Side, Stance};
use nalgebra::{DMatrix, DVector};
use numpy::{PyArray1, PyArray3, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyDict, PyList, PyString};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Registers this module's classes and functions (called once from `lib.rs`).
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<OperationalSpace>()?;
    m.add_class::<CogIk>()?;
    m.add_class::<BalanceController>()?;
    m.add_class::<BalanceTask>()?;
    m.add_function(wrap_pyfunction!(qr_law, m)?)?;
    m.add_function(wrap_pyfunction!(force_law, m)?)?;
    m.add_function(wrap_pyfunction!(project_consistent, m)?)?;
    m.add_function(wrap_pyfunction!(contact_jacobian, m)?)?;
    m.add_function(wrap_pyfunction!(contact_drift, m)?)?;
    m.add_function(wrap_pyfunction!(run_balance_task, m)?)?;
    m.add_function(wrap_pyfunction!(push_survives, m)?)?;
    m.add_function(wrap_pyfunction!(largest_survived_impulse, m)?)?;
    m.add_function(wrap_pyfunction!(convex_hull, m)?)?;
    m.add_function(wrap_pyfunction!(polygon_margin, m)?)?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------------------
// Argument helpers
// ---------------------------------------------------------------------------------------------------------



/// Runs a core call, turning a panic into a `RuntimeError`.
fn guard<T>(f: impl FnOnce() -> T) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(f)).map_err(internal)
}

/// `o` unless it is `None` or Python's `None`.
fn present<'a, 'py>(o: Option<&'a Bound<'py, PyAny>>) -> Option<&'a Bound<'py, PyAny>> {
    o.filter(|x| !x.is_none())
}



fn is_number(obj: &Bound<'_, PyAny>) -> bool {
    !obj.is_instance_of::<PyBool>() && (obj.is_instance_of::<pyo3::types::PyFloat>() || obj.is_instance_of::<pyo3::types::PyInt>())
        || obj.cast::<numpy::PyUntypedArray>().map(|a| a.ndim() == 0).unwrap_or(false)
        || obj.getattr("ndim").and_then(|d| d.extract::<usize>()).map(|d| d == 0).unwrap_or(false)
}

/// A number repeated `n` times, or an `(n,)` array.
fn scalar_or_vector(obj: &Bound<'_, PyAny>, name: &str, n: usize) -> PyResult<Vec<f64>> {
    if is_number(obj) {
        return Ok(vec![real(obj, name)?; n]);
    }
    Ok(vector(obj, name, n)?.slice().to_vec())
}

fn vec3(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec3> {
    let v = vector(obj, name, 3)?;
    let s = v.slice();
    Ok(Vec3::new(s[0], s[1], s[2]))
}

/// `(3,)` or a number (0 → zeros); `None` → zeros.
fn vec3_or_zero(obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Vec3> {
    match obj {
        None => Ok(Vec3::zeros()),
        Some(o) if o.is_none() => Ok(Vec3::zeros()),
        Some(o) => {
            let v = scalar_or_vector(o, name, 3)?;
            Ok(Vec3::new(v[0], v[1], v[2]))
        }
    }
}

// `numpy.ascontiguousarray`, not `numpy.array`: the data are read in memory order as row-major, and
// `numpy.array` keeps a Fortran-ordered input (a transpose, a column slice) Fortran-ordered.
static NP_ASCONTIGUOUS: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
static NP_FLOAT64: PyOnceLock<Py<PyAny>> = PyOnceLock::new();

/// `obj` as a float64 array of exactly `shape`, row-major, finite.
fn array_nd(obj: &Bound<'_, PyAny>, name: &str, shape: &[usize]) -> PyResult<Vec<f64>> {
    let py = obj.py();
    let shown = super::shape_str(shape);
    let array = NP_ASCONTIGUOUS.import(py, "numpy", "ascontiguousarray")?;
    let f64_ = NP_FLOAT64.import(py, "numpy", "float64")?;
    let conv = array
        .call1((obj, f64_))
        .map_err(|e| PyValueError::new_err(format!("{name} must be an array of float64 numbers of shape {shown}: {e}")))?;
    let a = conv.cast_into::<PyArrayDyn<f64>>().map_err(|_| PyValueError::new_err(format!("{name} must be a float64 array of shape {shown}")))?;
    if a.shape() != shape {
        return err(format!("{name} must have shape {shown}, got {}", super::shape_str(a.shape())));
    }
    let v = a.to_vec().map_err(|_| PyValueError::new_err(format!("{name}: could not read the array")))?;
    if !v.iter().all(|x| x.is_finite()) {
        return err(format!("{name} contains NaN or inf"));
    }
    Ok(v)
}

/// A rotation matrix `(3, 3)`: orthonormal to 1e-6, determinant +1.
fn rotation(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Mat3> {
    let v = array_nd(obj, name, &[3, 3])?;
    let r = Mat3::from_row_slice(&v);
    let e = (r.transpose() * r - Mat3::identity()).amax();
    if e > 1e-6 || r.determinant() < 0.0 {
        return err(format!("{name} must be a rotation matrix (orthonormal, determinant +1)"));
    }
    Ok(r)
}

/// Strings from a str (one) or an iterable of str.
fn strings(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<String>> {
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(vec![s.to_str()?.to_owned()]);
    }
    let it = obj.try_iter().map_err(|_| PyValueError::new_err(format!("{name} must be a list of names, got {}", type_name(obj))))?;
    let mut out = Vec::new();
    for x in it {
        out.push(string(&x?, &format!("each entry of {name}"))?);
    }
    Ok(out)
}

fn int_arg(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<i64> {
    if obj.is_instance_of::<PyBool>() {
        return err(format!("{name} must be an integer, got a bool"));
    }
    obj.extract::<i64>().map_err(|_| PyValueError::new_err(format!("{name} must be an integer, got {}", type_name(obj))))
}

fn dt_arg(dt: f64) -> PyResult<f64> {
    if !(dt.is_finite() && dt > 0.0 && dt <= 1.0) {
        return err(format!("dt must be in (0, 1] s, got {}", num(dt)));
    }
    Ok(dt)
}

// ---------------------------------------------------------------------------------------------------------
// Contacts and dynamics from (q, v)
// ---------------------------------------------------------------------------------------------------------

/// Number of actuated coordinates (all but a free-flyer root's six).
fn actuated(model: &floatbase::Model) -> usize {
    ctl::inverse_dynamics::actuated(model)
}

/// A contact set from a list of frame names (`None`: the NAO's soles), all active. Each frame must exist,
/// be on a moving body, appear once, and no two on one body; at most as many rows as joints.
fn contact_set(m: &Model, contacts: Option<&Bound<'_, PyAny>>) -> PyResult<ContactSet> {
    let names = match contacts {
        None => vec!["l_sole".to_string(), "r_sole".to_string()],
        Some(c) if c.is_none() => vec!["l_sole".to_string(), "r_sole".to_string()],
        Some(c) => strings(c, "contacts")?,
    };
    contact_set_from(m, &names)
}

fn contact_set_from(m: &Model, names: &[String]) -> PyResult<ContactSet> {
    let model = &m.model;
    let mut bodies: Vec<(usize, &str)> = Vec::new();
    for (i, n) in names.iter().enumerate() {
        let Some(&f) = m.frame_index.get(n) else {
            return err(format!("contacts: unknown frame '{n}'"));
        };
        if names[..i].contains(n) {
            return err(format!("contacts: '{n}' is listed twice"));
        }
        let j = model.frames[f].parent_joint;
        if j == 0 {
            return err(format!("contacts: frame '{n}' is fixed to the world"));
        }
        if let Some((_, other)) = bodies.iter().find(|(b, _)| *b == j) {
            return err(format!("contacts: '{other}' and '{n}' are on the same body (their constraints would be redundant)"));
        }
        bodies.push((j, n));
    }
    let nu = actuated(model);
    if 6 * names.len() > nu {
        return err(format!(
            "contacts: {} contacts constrain {} coordinates, more than the model's {nu} actuated ones",
            names.len(),
            6 * names.len()
        ));
    }
    let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    ContactSet::new(model, &refs).map_err(|e| PyValueError::new_err(format!("contacts: {e}")))
}

/// Rotor inertia per actuated coordinate: a number for all, or `(nu,)`.
fn armature_arg(model: &floatbase::Model, obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<f64>> {
    let nu = actuated(model);
    let a = match obj {
        None => return Ok(vec![0.0; nu]),
        Some(o) if o.is_none() => return Ok(vec![0.0; nu]),
        Some(o) => scalar_or_vector(o, "armature", nu)?,
    };
    if a.iter().any(|x| *x < 0.0) {
        return err("armature must be >= 0");
    }
    Ok(a)
}

/// `M + A` (armature on the actuated diagonal), `h`, and the contacts' `J_c` at `(q, v)`.
struct Dynamics {
    m: DMatrix<f64>,
    h: DVector<f64>,
    jc: DMatrix<f64>,
}

fn dynamics(m: &mut Model, q: &[f64], v: &[f64], contacts: &ContactSet, armature: &[f64]) -> PyResult<Dynamics> {
    m.guarded(|model, data| {
        compute_all_terms(model, data, q, v);
        let mut mm = data.mass_matrix.clone();
        for (&k, a) in model.actuated_dofs().iter().zip(armature) {
            mm[(k, k)] += a;
        }
        let h = DVector::from_column_slice(&data.tau);
        let mut jc = DMatrix::zeros(0, model.nv);
        contacts.jacobian(model, data, q, &mut jc);
        Dynamics { m: mm, h, jc }
    })
}

/// The QR law (Mistry, Buchli & Schaal 2010) at `(q, v)`: with `J_cᵀ = Q [R; 0]`,
/// `τ = (S_u Qᵀ Sᵀ)⁺ S_u Qᵀ (M q̈_ref + h)` and `λ = R⁻¹ S_c Qᵀ (M q̈_ref + h − Sᵀ τ)`.
/// Returns `{"tau": (nv − 6,), "lambda": (6·k,)}` (each contact's wrench `[f; n]`, world axes, moments
/// about the contact frame). `qdd_ref` must be consistent with the contacts (`project_consistent`).
#[pyfunction]
#[pyo3(signature = (model, q, v, qdd_ref, contacts = None, *, armature = None))]
fn qr_law<'py>(
    py: Python<'py>,
    mut model: PyRefMut<'py, Model>,
    q: &Bound<'py, PyAny>,
    v: &Bound<'py, PyAny>,
    qdd_ref: &Bound<'py, PyAny>,
    contacts: Option<&Bound<'py, PyAny>>,
    armature: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (q, v, a) = (model.config(q, "q")?, model.tangent(v, "v")?, model.tangent(qdd_ref, "qdd_ref")?);
    let set = contact_set(&model, contacts)?;
    let arm = armature_arg(&model.model, armature)?;
    let d = dynamics(&mut model, q.slice(), v.slice(), &set, &arm)?;
    let qdd = DVector::from_column_slice(a.slice());
    let core = &model.model;
    let sol = guard(|| ctl::qr_law(core, &d.m, &d.h, &d.jc, &qdd))?;
    let out = PyDict::new(py);
    out.set_item("tau", PyArray1::from_slice(py, sol.tau.as_slice()))?;
    out.set_item("lambda", PyArray1::from_slice(py, sol.lambda.as_slice()))?;
    Ok(out)
}

/// The force-measurement law at `(q, v)`: `τ = (S M⁻¹ Sᵀ)⁻¹ [S q̈_ref + S M⁻¹ (h − J_cᵀ λ)]` from the
/// measured contact wrenches `lambda_` (`(6·k,)`, as `qr_law` returns them); `(nv − 6,)`.
#[pyfunction]
#[pyo3(signature = (model, q, v, qdd_ref, lambda_, contacts = None, *, armature = None))]
#[allow(clippy::too_many_arguments)]
fn force_law<'py>(
    py: Python<'py>,
    mut model: PyRefMut<'py, Model>,
    q: &Bound<'py, PyAny>,
    v: &Bound<'py, PyAny>,
    qdd_ref: &Bound<'py, PyAny>,
    lambda_: &Bound<'py, PyAny>,
    contacts: Option<&Bound<'py, PyAny>>,
    armature: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (q, v, a) = (model.config(q, "q")?, model.tangent(v, "v")?, model.tangent(qdd_ref, "qdd_ref")?);
    let set = contact_set(&model, contacts)?;
    let l = vector(lambda_, "lambda_", set.rows())?;
    let arm = armature_arg(&model.model, armature)?;
    let d = dynamics(&mut model, q.slice(), v.slice(), &set, &arm)?;
    let (qdd, lam) = (DVector::from_column_slice(a.slice()), DVector::from_column_slice(l.slice()));
    let core = &model.model;
    let tau = guard(|| ctl::force_law(core, &d.m, &d.h, &d.jc, &lam, &qdd))?;
    Ok(PyArray1::from_slice(py, tau.as_slice()))
}

/// The nearest (Euclidean) acceleration to `qdd` that keeps the contacts:
/// `q̈ − J_c⁺ (J_c q̈ + J̇_c v)`, `(nv,)`.
#[pyfunction]
#[pyo3(signature = (model, q, v, qdd, contacts = None))]
fn project_consistent<'py>(
    py: Python<'py>,
    mut model: PyRefMut<'py, Model>,
    q: &Bound<'py, PyAny>,
    v: &Bound<'py, PyAny>,
    qdd: &Bound<'py, PyAny>,
    contacts: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (q, v, a) = (model.config(q, "q")?, model.tangent(v, "v")?, model.tangent(qdd, "qdd")?);
    let set = contact_set(&model, contacts)?;
    let (jc, drift) = model.guarded(|m, d| {
        let mut jc = DMatrix::zeros(0, m.nv);
        let mut drift = DVector::zeros(0);
        set.jacobian(m, d, q.slice(), &mut jc);
        set.drift(m, d, q.slice(), v.slice(), &mut drift);
        (jc, drift)
    })?;
    let mut x = DVector::from_column_slice(a.slice());
    let core = &model.model;
    guard(|| ctl::project_keeping_couplings(core, &jc, &drift, &mut x))?;
    Ok(PyArray1::from_slice(py, x.as_slice()))
}

/// The stacked contact Jacobian `J_c`, `(6·k, nv)`: each contact frame's local-world-aligned
/// `[ṗ; ω]` rows, in the order of `contacts`.
#[pyfunction]
#[pyo3(signature = (model, q, contacts = None))]
fn contact_jacobian<'py>(py: Python<'py>, mut model: PyRefMut<'py, Model>, q: &Bound<'py, PyAny>, contacts: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyAny>> {
    let q = model.config(q, "q")?;
    let set = contact_set(&model, contacts)?;
    let jc = model.guarded(|m, d| {
        let mut jc = DMatrix::zeros(0, m.nv);
        set.jacobian(m, d, q.slice(), &mut jc);
        jc
    })?;
    Ok(matrix_out(py, &jc).into_any())
}

/// The contacts' drift `J̇_c v`, `(6·k,)`: their classical accelerations `[p̈; ω̇]` at `q̈ = 0`.
#[pyfunction]
#[pyo3(signature = (model, q, v, contacts = None))]
fn contact_drift<'py>(
    py: Python<'py>,
    mut model: PyRefMut<'py, Model>,
    q: &Bound<'py, PyAny>,
    v: &Bound<'py, PyAny>,
    contacts: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (q, v) = (model.config(q, "q")?, model.tangent(v, "v")?);
    let set = contact_set(&model, contacts)?;
    let drift = model.guarded(|m, d| {
        let mut drift = DVector::zeros(0);
        set.drift(m, d, q.slice(), v.slice(), &mut drift);
        drift
    })?;
    Ok(PyArray1::from_slice(py, drift.as_slice()))
}

// ---------------------------------------------------------------------------------------------------------
// Operational space control
// ---------------------------------------------------------------------------------------------------------

/// Task rows from "position" / "orientation" / "pose" or a list of indices into `[ṗ; ω]`.
fn task_rows(obj: &Bound<'_, PyAny>) -> PyResult<Vec<usize>> {
    if let Ok(s) = obj.cast::<PyString>() {
        let s = s.to_str()?;
        return match s.to_ascii_lowercase().as_str() {
            "position" => Ok(ctl::osc::POSITION.to_vec()),
            "orientation" => Ok(ctl::osc::ORIENTATION.to_vec()),
            "pose" => Ok(ctl::osc::POSE.to_vec()),
            _ => err(format!("rows must be 'position', 'orientation', 'pose' or a list of row indices in 0..6, got '{s}'")),
        };
    }
    let it = obj
        .try_iter()
        .map_err(|_| PyValueError::new_err(format!("rows must be 'position', 'orientation', 'pose' or a list of row indices in 0..6, got {}", type_name(obj))))?;
    let mut rows = Vec::new();
    for x in it {
        let r = int_arg(&x?, "each entry of rows")?;
        if !(0..6).contains(&r) {
            return err(format!("rows: row indices must be in 0..6 ([vx vy vz wx wy wz]), got {r}"));
        }
        if rows.contains(&(r as usize)) {
            return err(format!("rows: row {r} is listed twice"));
        }
        rows.push(r as usize);
    }
    if rows.is_empty() {
        return err("rows must not be empty");
    }
    Ok(rows)
}

/// A per-coordinate drive parameter (`armature`, `damping`): a number for the actuated coordinates (the
/// free flyer's six and the couplings' secondaries get 0), or `(nv,)`.
fn drive_param(model: &floatbase::Model, obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Vec<f64>> {
    let nv = model.nv;
    let actuated = model.actuated_dofs();
    let out = match obj {
        None => vec![0.0; nv],
        Some(o) if o.is_none() => vec![0.0; nv],
        Some(o) if is_number(o) => {
            let x = real(o, name)?;
            (0..nv).map(|k| if actuated.contains(&k) { x } else { 0.0 }).collect()
        }
        Some(o) => vector(o, name, nv)?.slice().to_vec(),
    };
    if out.iter().any(|x| *x < 0.0) {
        return err(format!("{name} must be >= 0"));
    }
    Ok(out)
}

/// Operational space control (Khatib 1987) of one frame of a model.
///
/// `OperationalSpace(model, frame, rows="position", *, armature=0, damping=0)`; `update(q, v)` computes
/// `J` (local-world-aligned rows), `Λ = (J M⁻¹ Jᵀ)⁻¹`, `μ`, `p`, `J̄ = M⁻¹ Jᵀ Λ`; `control(...)` returns
/// `τ = Jᵀ (Λ ẍ_ref + μ + p) + (I − Jᵀ J̄ᵀ) τ_null` with `ẍ_ref = ẍ_d + K_d (ẋ_d − ẋ) + K_p e`.
/// `τ` has `nv` entries (a full generalized force: use it with a fixed base). With coupled joints the law
/// uses the constrained inverse inertia and `motor_torques` is the motors' command `u = Gᵀ τ`.
#[pyclass(module = "floatbase._floatbase", name = "OperationalSpace")]
pub struct OperationalSpace {
    osc: CoreOsc,
    m: Model,
    frame_name: String,
    updated: bool,
}

impl OperationalSpace {
    fn need_update(&self) -> PyResult<()> {
        if self.updated {
            Ok(())
        } else {
            err("call update(q, v) first")
        }
    }
    fn has_position(&self) -> bool {
        self.osc.rows().iter().any(|&r| r < 3)
    }
    fn has_orientation(&self) -> bool {
        self.osc.rows().iter().any(|&r| r >= 3)
    }
}

#[pymethods]
impl OperationalSpace {
    #[new]
    #[pyo3(signature = (model, frame, rows = None, *, armature = None, damping = None, singular_threshold = None))]
    fn new(
        model: PyRef<'_, Model>,
        frame: &Bound<'_, PyAny>,
        rows: Option<&Bound<'_, PyAny>>,
        armature: Option<&Bound<'_, PyAny>>,
        damping: Option<&Bound<'_, PyAny>>,
        singular_threshold: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<OperationalSpace> {
        let fid = model.frame(frame)?;
        let core = &model.model;
        let frame_name = core.frames[fid].name.clone();
        if core.frames[fid].parent_joint == 0 {
            return err(format!("frame '{frame_name}' is fixed to the world: there is no task to control"));
        }
        let rows = match rows {
            None => ctl::osc::POSITION.to_vec(),
            Some(r) => task_rows(r)?,
        };
        let arm = drive_param(core, armature, "armature")?;
        let damp = drive_param(core, damping, "damping")?;
        let mut osc = guard(|| CoreOsc::new(core, fid, &rows))?;
        osc.armature = arm;
        osc.damping = damp;
        if let Some(t) = singular_threshold {
            osc.singular_threshold = non_negative(t, "singular_threshold")?;
        }
        let m = Model::build(core.clone(), model.source.clone());
        Ok(OperationalSpace { osc, m, frame_name, updated: false })
    }

    fn __repr__(&self) -> String {
        format!("floatbase.OperationalSpace(frame='{}', rows={:?})", self.frame_name, self.osc.rows())
    }

    /// The task frame's name.
    #[getter]
    fn frame(&self) -> &str {
        &self.frame_name
    }
    /// The task rows (indices into `[vx vy vz wx wy wz]`).
    #[getter]
    fn rows(&self) -> Vec<usize> {
        self.osc.rows().to_vec()
    }
    /// Task dimension `m`.
    #[getter]
    fn dim(&self) -> usize {
        self.osc.dim()
    }

    /// Computes every task-space term at `(q, v)`.
    fn update(&mut self, q: &Bound<'_, PyAny>, v: &Bound<'_, PyAny>) -> PyResult<()> {
        let (q, v) = (self.m.config(q, "q")?, self.m.tangent(v, "v")?);
        let osc = &mut self.osc;
        self.m.guarded(|m, d| osc.update(m, d, q.slice(), v.slice()))?;
        self.updated = true;
        Ok(())
    }

    /// `τ` (`nv`,) for a target: `target_position` (3,) when the task has position rows, `target_rotation`
    /// (3, 3) when it has orientation rows; `target_velocity`, `target_acceleration` (`m`,) or a number
    /// (task rows in order, `[ṗ; ω]`); `kp`, `kd` numbers or (`m`,); `tau_null` (`nv`,) acts only in the
    /// task's null space.
    #[pyo3(signature = (target_position = None, target_velocity = None, target_acceleration = None, kp = None, kd = None, tau_null = None, *, target_rotation = None))]
    #[allow(clippy::too_many_arguments)]
    fn control<'py>(
        &mut self,
        py: Python<'py>,
        target_position: Option<&Bound<'py, PyAny>>,
        target_velocity: Option<&Bound<'py, PyAny>>,
        target_acceleration: Option<&Bound<'py, PyAny>>,
        kp: Option<&Bound<'py, PyAny>>,
        kd: Option<&Bound<'py, PyAny>>,
        tau_null: Option<&Bound<'py, PyAny>>,
        target_rotation: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.need_update()?;
        let rows = self.osc.rows().to_vec();
        let m = rows.len();
        let mut placement = SE3::identity();
        match (present(target_position), self.has_position()) {
            (Some(p), true) => placement.trans = vec3(p, "target_position")?,
            (None, true) => return err("target_position (3,) is required: the task has position rows"),
            (Some(_), false) => return err("target_position given, but the task has no position rows (use target_rotation)"),
            (None, false) => {}
        }
        match (present(target_rotation), self.has_orientation()) {
            (Some(r), true) => placement.rot = rotation(r, "target_rotation")?,
            (None, true) => return err("target_rotation (3, 3) is required: the task has orientation rows"),
            (Some(_), false) => return err("target_rotation given, but the task has no orientation rows"),
            (None, false) => {}
        }
        let rowvec = |o: Option<&Bound<'py, PyAny>>, name: &str, default: f64| -> PyResult<Vec6> {
            let v = match present(o) {
                None => vec![default; m],
                Some(x) => scalar_or_vector(x, name, m)?,
            };
            let mut out = Vec6::zeros();
            for (i, &r) in rows.iter().enumerate() {
                out[r] = v[i];
            }
            Ok(out)
        };
        let target = TaskTarget { placement, velocity: rowvec(target_velocity, "target_velocity", 0.0)?, acceleration: rowvec(target_acceleration, "target_acceleration", 0.0)? };
        let gains = TaskGains { kp: rowvec(kp, "kp", 100.0)?, kd: rowvec(kd, "kd", 20.0)? };
        if gains.kp.iter().chain(gains.kd.iter()).any(|x| *x < 0.0) {
            return err("kp and kd must be >= 0");
        }
        let nv = self.m.model.nv;
        let t0 = match present(tau_null) {
            Some(t) => Some(vector(t, "tau_null", nv)?.slice().to_vec()),
            None => None,
        };
        let osc = &mut self.osc;
        let tau = guard(|| osc.control(&target, &gains, t0.as_deref()).to_vec())?;
        Ok(PyArray1::from_vec(py, tau))
    }

    /// `τ = Jᵀ (Λ ẍ_ref + μ + p) + (I − Jᵀ J̄ᵀ) τ_null` for a given task acceleration `xdd_ref` (`m`,).
    #[pyo3(signature = (xdd_ref, tau_null = None))]
    fn torque_for<'py>(&mut self, py: Python<'py>, xdd_ref: &Bound<'py, PyAny>, tau_null: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.need_update()?;
        let x = vector(xdd_ref, "xdd_ref", self.osc.dim())?.slice().to_vec();
        let nv = self.m.model.nv;
        let t0 = match tau_null.filter(|t| !t.is_none()) {
            Some(t) => Some(vector(t, "tau_null", nv)?.slice().to_vec()),
            None => None,
        };
        let osc = &mut self.osc;
        let tau = guard(|| osc.torque_for(&x, t0.as_deref()).to_vec())?;
        Ok(PyArray1::from_vec(py, tau))
    }

    /// `(I − Jᵀ J̄ᵀ) tau`, the part of `tau` (`nv`,) that does not accelerate the task.
    fn project_null<'py>(&self, py: Python<'py>, tau: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.need_update()?;
        let nv = self.m.model.nv;
        let t = vector(tau, "tau", nv)?;
        let mut out = vec![0.0; nv];
        guard(|| self.osc.project_null(t.slice(), &mut out))?;
        Ok(PyArray1::from_vec(py, out))
    }

    /// The task acceleration `ẍ = J v̇ + J̇ v` (`m`,) of a generalized acceleration `vdot` (`nv`,).
    fn task_acceleration<'py>(&self, py: Python<'py>, vdot: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.need_update()?;
        let a = vector(vdot, "vdot", self.m.model.nv)?;
        let mut out = vec![0.0; self.osc.dim()];
        guard(|| self.osc.task_acceleration(a.slice(), &mut out))?;
        Ok(PyArray1::from_vec(py, out))
    }

    /// `Λ = (J M⁻¹ Jᵀ)⁻¹`, (m, m).
    #[getter]
    fn lambda_<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        matrix_out(py, &self.osc.lambda).into_any()
    }
    /// `J M⁻¹ Jᵀ`, (m, m).
    #[getter]
    fn lambda_inv<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        matrix_out(py, &self.osc.lambda_inv).into_any()
    }
    /// Coriolis and centrifugal task force `μ = Λ (J M⁻¹ (h − g) − J̇ v)`, (m,).
    #[getter]
    fn mu<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.osc.mu.as_slice())
    }
    /// Gravity task force `p = Λ J M⁻¹ g`, (m,).
    #[getter]
    fn p<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.osc.p.as_slice())
    }
    /// The inertia-weighted pseudo-inverse `J̄ = M⁻¹ Jᵀ Λ`, (nv, m).
    #[getter]
    fn jbar<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        matrix_out(py, &self.osc.jbar).into_any()
    }
    /// The task Jacobian `J` (local-world-aligned rows), (m, nv).
    #[getter]
    fn jacobian<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        matrix_out(py, &self.osc.jacobian).into_any()
    }
    /// `J̇ v`, (m,).
    #[getter]
    fn drift<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.osc.drift.as_slice())
    }
    /// The task velocity `ẋ = J v`, (m,).
    #[getter]
    fn velocity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.osc.velocity.as_slice())
    }
    /// The frame's world pose at the last update, 4x4.
    #[getter]
    fn placement<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        homogeneous_out(py, &self.osc.placement).into_any()
    }
    /// `h(q, v) + D v`, (nv,).
    #[getter]
    fn h<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.osc.h.as_slice())
    }
    /// `g(q)`, (nv,).
    #[getter]
    fn g<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.osc.g.as_slice())
    }
    /// The last task force `F` and reference `ẍ_ref`, (m,), and torque `τ`, (nv,).
    #[getter]
    fn force<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.osc.force.as_slice())
    }
    #[getter]
    fn xdd_ref<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.osc.xdd_ref.as_slice())
    }
    #[getter]
    fn tau<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.osc.tau.as_slice())
    }
    /// The motors' command `u = Gᵀ τ` of the last torque, (nu,) in `model.actuated_joint_names` order
    /// for a fixed base: `tau` itself without couplings, the coupled joints' torques summed into their
    /// one motor with them (the law accounts for the coupling: `B u` gives the task its `ẍ_ref`).
    #[getter]
    fn motor_torques<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.need_update()?;
        let mut u = vec![0.0; self.osc.tau.len() - self.m.model.declarations.couplings.len()];
        self.osc.motor_torques(&mut u);
        Ok(PyArray1::from_vec(py, u))
    }
    /// The damping `δ` added to `J M⁻¹ Jᵀ` at the last update (0 away from singularities).
    #[getter]
    fn regularization(&self) -> f64 {
        self.osc.regularization
    }
}

// ---------------------------------------------------------------------------------------------------------
// COG inverse kinematics
// ---------------------------------------------------------------------------------------------------------

/// The velocity coordinate of a 1-DoF joint by name.
fn joint_dof(model: &floatbase::Model, name: &str, what: &str) -> PyResult<usize> {
    let j = model.joint_id(name).map_err(|_| PyValueError::new_err(format!("{what}: unknown joint '{name}'")))?;
    let jt = &model.joints[j];
    if jt.nv() != 1 || matches!(jt.kind, JointKind::FreeFlyer | JointKind::Universe) {
        return err(format!("{what}: joint '{name}' is not a 1-DoF joint"));
    }
    Ok(jt.idx_v)
}

fn joint_name_of_dof(model: &floatbase::Model, dof: usize) -> String {
    model.joints[model.dof_joint[dof]].name.clone()
}

/// COG inverse kinematics with the constraint-projected COG Jacobian and a null-space posture task.
///
/// `CogIk(model, q0, *, com_gain=20, posture_gain=2, damping=1e-8, accel_filter=0.02)`; `step(com,
/// com_vel, contacts, joints, dt)` returns `v_des` with `J_c v_des = 0` on the contacts and
/// `J_cog v_des = k_p (com − x_cog) + com_vel`, and integrates `q_des`.
#[pyclass(module = "floatbase._floatbase", name = "CogIk")]
pub struct CogIk {
    ik: ctl::CogIk,
    m: Model,
}

#[pymethods]
impl CogIk {
    #[new]
    #[pyo3(signature = (model, q0, *, com_gain = 20.0, posture_gain = 2.0, damping = 1e-8, accel_filter = 0.02))]
    fn new(
        model: PyRef<'_, Model>,
        q0: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = crate::args::com_gain_number)] com_gain: f64,
        #[pyo3(from_py_with = crate::args::posture_gain_number)] posture_gain: f64,
        #[pyo3(from_py_with = crate::args::damping_number)] damping: f64,
        #[pyo3(from_py_with = crate::args::accel_filter_number)] accel_filter: f64,
    ) -> PyResult<CogIk> {
        let q0 = model.config(q0, "q0")?;
        for (x, name) in [(com_gain, "com_gain"), (posture_gain, "posture_gain"), (damping, "damping")] {
            if !(x.is_finite() && x >= 0.0) {
                return err(format!("{name} must be a finite number >= 0, got {}", num(x)));
            }
        }
        if !(accel_filter.is_finite() && accel_filter > 0.0) {
            return err(format!("accel_filter must be a finite number > 0, got {}", num(accel_filter)));
        }
        let core = &model.model;
        let mut ik = guard(|| ctl::CogIk::new(core, q0.slice()))?;
        ik.com_gain = com_gain;
        ik.posture_gain = posture_gain;
        ik.damping = damping;
        ik.accel_filter = accel_filter;
        Ok(CogIk { ik, m: Model::build(core.clone(), model.source.clone()) })
    }

    /// One IK step of `dt` toward the COG target `com` (3,) moving at `com_vel` (3,), with the `contacts`
    /// (frame names, default both soles; `[]` for none) held still and `joints` (`{name: velocity}`)
    /// moving at their own rates; returns `v_des` (`nv`,).
    #[pyo3(signature = (com, com_vel = None, contacts = None, dt = 0.001, *, joints = None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        com: &Bound<'py, PyAny>,
        com_vel: Option<&Bound<'py, PyAny>>,
        contacts: Option<&Bound<'py, PyAny>>,
        #[pyo3(from_py_with = crate::args::dt_number)] dt: f64,
        joints: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let c = vec3(com, "com")?;
        let cv = vec3_or_zero(com_vel, "com_vel")?;
        let dt = dt_arg(dt)?;
        let set = contact_set(&self.m, contacts)?;
        let mut rows = Vec::new();
        if let Some(j) = joints.filter(|j| !j.is_none()) {
            let d = j.cast::<PyDict>().map_err(|_| PyValueError::new_err("joints must be a dict {joint name: velocity}"))?;
            for (k, v) in d.iter() {
                let name = string(&k, "joints: each key")?;
                let dof = joint_dof(&self.m.model, &name, "joints")?;
                rows.push(JointRow { dof, velocity: real(&v, &format!("joints['{name}']"))? });
            }
        }
        if set.rows() + rows.len() > actuated(&self.m.model) {
            return err("contacts and joints constrain more coordinates than the model has joints");
        }
        let (ik, model) = (&mut self.ik, &self.m.model);
        let v = guard(|| ik.step(model, &set, &rows, &[], &c, &cv, dt).as_slice().to_vec())?;
        Ok(PyArray1::from_vec(py, v))
    }

    /// Restarts at `q` at rest (the posture stays).
    fn reset(&mut self, q: &Bound<'_, PyAny>) -> PyResult<()> {
        let q = self.m.config(q, "q")?;
        self.ik.reset(q.slice());
        Ok(())
    }

    /// The COG of `q_des`, (3,).
    fn com<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (ik, model) = (&mut self.ik, &self.m.model);
        let c = guard(|| ik.com(model))?;
        Ok(PyArray1::from_slice(py, c.as_slice()))
    }

    /// The desired configuration (`nq`,).
    #[getter]
    fn q_des<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.ik.q_des)
    }
    /// The desired velocity of the last step (`nv`,).
    #[getter]
    fn v_des<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.ik.v_des.as_slice())
    }
    /// The desired acceleration (low-passed difference of `v_des`), (`nv`,).
    #[getter]
    fn a_des<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.ik.a_des.as_slice())
    }
    /// The nominal posture of the null-space task (`nq`,).
    #[getter]
    fn posture<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.ik.posture)
    }
    #[setter]
    fn set_posture(&mut self, q: &Bound<'_, PyAny>) -> PyResult<()> {
        let q = self.m.config(q, "posture")?;
        self.ik.posture.copy_from_slice(q.slice());
        Ok(())
    }
    #[getter]
    fn com_gain(&self) -> f64 {
        self.ik.com_gain
    }
    #[getter]
    fn posture_gain(&self) -> f64 {
        self.ik.posture_gain
    }
}

// ---------------------------------------------------------------------------------------------------------
// The balance controller
// ---------------------------------------------------------------------------------------------------------

fn side_arg(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Side> {
    Side::parse(&string(obj, name)?, name).map_err(spec_error)
}

/// Task parameters and/or controller gains from the keyword arguments of `callable` (the core's
/// `BalanceTaskKwargs` and `BalanceGainsKwargs`): an unknown one is a `TypeError`, a bad value a
/// `ValueError` naming it.
fn parse_kwargs(py: Python<'_>, callable: &str, kw: Option<&Bound<'_, PyDict>>, params: bool, gains: bool) -> PyResult<(BalanceTaskParams, BalanceGains)> {
    let pn: &[&str] = if params { BalanceTaskKwargs::names() } else { &[] };
    let gn: &[&str] = if gains { BalanceGainsKwargs::names() } else { &[] };
    let (pd, gd) = (PyDict::new(py), PyDict::new(py));
    for (k, v) in kw.into_iter().flat_map(|d| d.iter()) {
        let key = string(&k, "argument names")?;
        match (pn.contains(&key.as_str()), gn.contains(&key.as_str())) {
            (true, _) => pd.set_item(k, v)?,
            (_, true) => gd.set_item(k, v)?,
            _ => return Err(unexpected_keyword(callable, &key, &[pn, gn].concat())),
        }
    }
    let p = BalanceTaskParams::from_kwargs(&kwargs(py, callable, Some(&pd), &[])?).map_err(spec_error)?;
    let g = BalanceGains::from_kwargs(&kwargs(py, callable, Some(&gd), &[])?).map_err(spec_error)?;
    Ok((p, g))
}

fn gains_dict<'py>(py: Python<'py>, g: &BalanceGains) -> PyResult<Bound<'py, PyDict>> {
    kwargs_dict(py, &g.to_kwargs())
}

fn params_dict<'py>(py: Python<'py>, p: &BalanceTaskParams) -> PyResult<Bound<'py, PyDict>> {
    kwargs_dict(py, &p.to_kwargs())
}

/// A frame pose target `{position (3,), rotation (3, 3) = I, velocity (3,) = 0, angular_velocity (3,) = 0,
/// gain = 20}` for the IK.
fn frame_row(m: &Model, name: &str, spec: &Bound<'_, PyAny>) -> PyResult<FrameRow> {
    let what = format!("frames['{name}']");
    let Some(&frame) = m.frame_index.get(name) else {
        return err(format!("frames: unknown frame '{name}'"));
    };
    if m.model.frames[frame].parent_joint == 0 {
        return err(format!("frames: frame '{name}' is fixed to the world"));
    }
    let d = spec.cast::<PyDict>().map_err(|_| PyValueError::new_err(format!("{what} must be a dict with position, rotation, velocity, angular_velocity, gain")))?;
    let mut row = FrameRow { frame, position: Vec3::zeros(), rotation: Mat3::identity(), velocity: Vec3::zeros(), angular_velocity: Vec3::zeros(), gain: 20.0 };
    let mut have_position = false;
    for (k, v) in d.iter() {
        let key = string(&k, &format!("{what}: keys"))?;
        match key.as_str() {
            "position" => {
                row.position = vec3(&v, &format!("{what}['position']"))?;
                have_position = true;
            }
            "rotation" => row.rotation = rotation(&v, &format!("{what}['rotation']"))?,
            "velocity" => row.velocity = vec3(&v, &format!("{what}['velocity']"))?,
            "angular_velocity" => row.angular_velocity = vec3(&v, &format!("{what}['angular_velocity']"))?,
            "gain" => row.gain = non_negative(&v, &format!("{what}['gain']"))?,
            other => return err(format!("{what}: unknown key '{other}'; the keys are position, rotation, velocity, angular_velocity, gain")),
        }
    }
    if !have_position {
        return err(format!("{what} needs a 'position'"));
    }
    Ok(row)
}

fn frame_row_dict<'py>(py: Python<'py>, model: &floatbase::Model, f: &FrameRow) -> PyResult<(String, Bound<'py, PyDict>)> {
    let d = PyDict::new(py);
    d.set_item("position", PyArray1::from_slice(py, f.position.as_slice()))?;
    let r: Vec<f64> = (0..3).flat_map(|i| (0..3).map(move |j| (i, j))).map(|(i, j)| f.rotation[(i, j)]).collect();
    d.set_item("rotation", PyArray1::from_vec(py, r).reshape([3, 3])?)?;
    d.set_item("velocity", PyArray1::from_slice(py, f.velocity.as_slice()))?;
    d.set_item("angular_velocity", PyArray1::from_slice(py, f.angular_velocity.as_slice()))?;
    d.set_item("gain", f.gain)?;
    Ok((model.frames[f.frame].name.clone(), d))
}

/// The balance controller on the NAO: COG IK gives `q_des, v_des, q̈_des`; a joint PD gives
/// `q̈_ref = q̈_des + K_d (v_des − v) + K_p (q_des ⊖ q)`, projected to be consistent with the active soles;
/// the QR law turns it into torques, plus friction compensation. One `compute` per servo tick.
///
/// `BalanceController(model, q0, *, kp=400, kd=40, com_gain=10, posture_gain=2, armature=0.005,
/// damping=0.05, coulomb=0.02, coulomb_velocity=0.05)`: the model needs the frames `l_sole`, `r_sole`.
#[pyclass(module = "floatbase._floatbase", name = "BalanceController")]
pub struct BalanceController {
    ctrl: ctl::BalanceController,
    m: Model,
}

#[pymethods]
impl BalanceController {
    #[new]
    #[pyo3(signature = (model, q0, **gains))]
    fn new(model: PyRef<'_, Model>, q0: &Bound<'_, PyAny>, gains: Option<&Bound<'_, PyDict>>) -> PyResult<BalanceController> {
        let q0 = model.config(q0, "q0")?;
        let (_, g) = parse_kwargs(model.py(), "BalanceController", gains, false, true)?;
        if !model.model.has_floating_base() {
            return err("the balance controller needs a floating-base model");
        }
        let names = ["l_sole".to_string(), "r_sole".to_string()];
        let set = contact_set_from(&model, &names).map_err(|_| PyValueError::new_err("model: the balance controller needs the frames 'l_sole' and 'r_sole' (the NAO's soles)"))?;
        let core = model.model.clone();
        let ctrl = guard(|| ctl::BalanceController::new(core, set, q0.slice(), g))?;
        Ok(BalanceController { ctrl, m: Model::build(model.model.clone(), model.source.clone()) })
    }

    /// Joint torques (`nu`,) for the measured state `q, v` at one tick of `dt`, toward the COG target
    /// `com` (3,) moving at `com_vel` (3,). Every input of the tick is an argument (nothing is kept from
    /// an earlier call but the controller's own state). `contacts`: the active soles, a dict `{"l_sole":
    /// bool, "r_sole": bool}` (an unnamed sole stays active) or a list of the active ones; `joints`:
    /// joints on their own trajectory, `{name: (position, velocity)}`; `frames`: frames on a pose
    /// trajectory, `{name: {position, rotation, velocity, angular_velocity, gain}}` (a foot being put
    /// down). `law`: `"qr"` (the QR law) or `"force"` (the force-measurement law, fed `measured`: the
    /// measured wrenches `[f; n]` of the active soles, `(6·active,)`, world axes, moments about each sole
    /// frame, in the order l_sole, r_sole). `posture_offset` (`nq`,): added to the posture the
    /// controller holds, for this tick.
    #[pyo3(signature = (q, v, com, com_vel = None, contacts = None, joints = None, dt = 0.001, *, frames = None, law = None, measured = None, posture_offset = None))]
    #[allow(clippy::too_many_arguments)]
    fn compute<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        com: &Bound<'py, PyAny>,
        com_vel: Option<&Bound<'py, PyAny>>,
        contacts: Option<&Bound<'py, PyAny>>,
        joints: Option<&Bound<'py, PyAny>>,
        #[pyo3(from_py_with = crate::args::dt_number)] dt: f64,
        frames: Option<&Bound<'py, PyAny>>,
        law: Option<&Bound<'py, PyAny>>,
        measured: Option<&Bound<'py, PyAny>>,
        posture_offset: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, v) = (self.m.config(q, "q")?, self.m.tangent(v, "v")?);
        let mut targets = BalanceTargets { com: vec3(com, "com")?, com_vel: vec3_or_zero(com_vel, "com_vel")?, joints: Vec::new(), frames: Vec::new() };
        let dt = dt_arg(dt)?;
        let names = self.ctrl.contacts().names.clone();
        let mut flags = vec![true; names.len()];
        if let Some(c) = contacts.filter(|c| !c.is_none()) {
            if let Ok(d) = c.cast::<PyDict>() {
                for (k, val) in d.iter() {
                    let key = string(&k, "contacts: each key")?;
                    let Some(i) = names.iter().position(|n| *n == key) else {
                        return err(format!("contacts: unknown contact '{key}'; the contacts are {}", names.join(", ")));
                    };
                    flags[i] = boolean(&val, &format!("contacts['{key}']"))?;
                }
            } else {
                let active = strings(c, "contacts")?;
                for a in &active {
                    if !names.contains(a) {
                        return err(format!("contacts: unknown contact '{a}'; the contacts are {}", names.join(", ")));
                    }
                }
                for (i, n) in names.iter().enumerate() {
                    flags[i] = active.contains(n);
                }
            }
        }
        let model = &self.m.model;
        if let Some(j) = joints.filter(|j| !j.is_none()) {
            let d = j.cast::<PyDict>().map_err(|_| PyValueError::new_err("joints must be a dict {joint name: (position, velocity)}"))?;
            for (k, val) in d.iter() {
                let name = string(&k, "joints: each key")?;
                let dof = joint_dof(model, &name, "joints")?;
                let pv = array_nd(&val, &format!("joints['{name}']"), &[2])?;
                targets.joints.push((dof, pv[0], pv[1]));
            }
        }
        if let Some(f) = frames.filter(|f| !f.is_none()) {
            let d = f.cast::<PyDict>().map_err(|_| PyValueError::new_err("frames must be a dict {frame name: {position, rotation, ...}}"))?;
            for (k, val) in d.iter() {
                let name = string(&k, "frames: each key")?;
                targets.frames.push(frame_row(&self.m, &name, &val)?);
            }
        }
        let rows = 6 * flags.iter().filter(|f| **f).count() + targets.joints.len() + 6 * targets.frames.len();
        if rows > actuated(model) {
            return err("contacts, joints and frames constrain more coordinates than the model has joints");
        }
        let force = match present(law) {
            None => false,
            Some(l) => match string(l, "law")?.as_str() {
                "qr" => false,
                "force" => true,
                other => return err(format!("law must be 'qr' or 'force', got '{other}'")),
            },
        };
        let k = 6 * flags.iter().filter(|f| **f).count();
        let wrenches = match (force, present(measured)) {
            (true, Some(m)) => Some(vector(m, "measured", k)?),
            (true, None) => return err(format!("measured: law='force' needs the measured wrenches of the active soles, an array of shape ({k},)")),
            (false, Some(_)) => return err("measured: only law='force' reads measured wrenches (law is 'qr')"),
            (false, None) => None,
        };
        let offset = match present(posture_offset) {
            Some(o) => Some(vector(o, "posture_offset", self.m.model.nq)?),
            None => None,
        };
        let law = match &wrenches {
            Some(w) => ctl::InverseDynamicsLaw::ForceMeasurement { measured: w.slice() },
            None => ctl::InverseDynamicsLaw::Qr,
        };
        let inputs = ctl::ControlInputs { targets: &targets, active: &flags, law, posture_offset: offset.as_ref().map(|o| o.slice()), dt };
        let ctrl = &mut self.ctrl;
        let tau = guard(|| ctrl.compute(q.slice(), v.slice(), &inputs).map(|s| s.tau.as_slice().to_vec()))?.map_err(|e| PyValueError::new_err(e.to_string()))?;
        if tau.iter().any(|x| !x.is_finite()) {
            // Finite inputs so far out of range that the law overflows (e.g. a COG target 1e300 m away):
            // an error, not NaN torques handed on.
            return err("the law's torques are not finite: its inputs (targets, offsets, joint rows, state) are out of range; the IK took them in, so reset(q) the controller before its next tick".to_string());
        }
        Ok(PyArray1::from_vec(py, tau))
    }

    /// Restarts the IK (and its posture) at the measured configuration `q`.
    fn reset(&mut self, q: &Bound<'_, PyAny>) -> PyResult<()> {
        let q = self.m.config(q, "q")?;
        self.ctrl.reset(q.slice());
        Ok(())
    }

    /// The contact wrenches the last torques imply (`6·active`,): `[f; n]` per active sole.
    #[getter]
    fn last_lambda<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.ctrl.last.lambda.as_slice())
    }
    /// The last torques (`nu`,).
    #[getter]
    fn last_tau<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.ctrl.last.tau.as_slice())
    }
    /// The last consistent reference acceleration `q̈_ref` (`nv`,).
    #[getter]
    fn qdd_ref<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.ctrl.qdd_ref.as_slice())
    }
    /// The IK's desired configuration (`nq`,), velocity and acceleration (`nv`,).
    #[getter]
    fn q_des<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.ctrl.ik.q_des)
    }
    #[getter]
    fn v_des<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.ctrl.ik.v_des.as_slice())
    }
    #[getter]
    fn a_des<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.ctrl.ik.a_des.as_slice())
    }
    /// The active flag of each sole, `{"l_sole": bool, "r_sole": bool}`, as of the last `compute`.
    #[getter]
    fn contacts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let set = self.ctrl.contacts();
        for (n, a) in set.names.iter().zip(&set.active) {
            d.set_item(n, *a)?;
        }
        Ok(d)
    }
    /// The gains, as the keyword arguments that rebuild them.
    #[getter]
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        gains_dict(py, &self.ctrl.gains)
    }
    /// The number of torques.
    #[getter]
    fn nu(&self) -> usize {
        actuated(&self.m.model)
    }
}

// ---------------------------------------------------------------------------------------------------------
// The balance task
// ---------------------------------------------------------------------------------------------------------

/// The task's phases in order: `(name, start, duration)`, as `BalanceTask::new` lays them out.
fn segments(p: &BalanceTaskParams) -> Vec<(Phase, f64, f64)> {
    let mut out = Vec::new();
    let mut t = 0.0;
    let mut add = |phase: Phase, d: f64| {
        out.push((phase, t, d));
        t += d;
    };
    add(Phase::Pause, p.start_pause);
    for &s in &p.sides {
        add(Phase::Shift(s), p.shift_time);
        add(Phase::Lift(s), p.lift_time);
        add(Phase::Balance(s), p.balance_time);
        add(Phase::PutDown(s), p.down_time);
        add(Phase::Settle(s), p.settle_time);
        add(Phase::ShiftBack(s), p.back_time);
        add(Phase::Pause, p.pause);
    }
    out
}

fn segments_list<'py>(py: Python<'py>, p: &BalanceTaskParams) -> PyResult<Bound<'py, PyList>> {
    let l = PyList::empty(py);
    for (phase, start, d) in segments(p) {
        l.append((phase.name(), start, d))?;
    }
    Ok(l)
}

fn check_nao_task(m: &Model) -> PyResult<()> {
    for f in ["l_sole", "r_sole", "LFsrFL_frame", "RFsrFL_frame"] {
        if !m.frame_index.contains_key(f) {
            return err(format!("the balance task needs the NAO (its soles and foot force sensors): the model has no frame '{f}'"));
        }
    }
    if !m.model.has_floating_base() {
        return err("the balance task needs a floating-base model");
    }
    Ok(())
}

/// SL's balance task as a phase machine: shift the COG over the stance foot (min-jerk), lift the other
/// leg (min-jerk joint trajectory), balance on one foot, put the foot down (min-jerk line to where it was
/// released), settle, shift back; then the other side.
///
/// `BalanceTask(model, q0, **params)` with `start_pause=0.5, shift_time=2, lift_time=1.5,
/// balance_time=10, down_time=1.5, settle_time=0.3, back_time=2, pause=0.5` (s), `lift=(-0.35, 0.7,
/// -0.35)` (hip, knee, ankle pitch change, rad), `lift_roll=0` (rad: the lifted leg's hip rolled away from
/// the stance leg over the lift, its ankle back; `NaoOneLeg-v4` lifts with `lift=(-0.75, 1.5, -0.75),
/// lift_roll=0.2`), `sides=("left", "right")` (stance sides in order), `com_offset=(0, 0)` (m, COG target
/// offset from the stance foot's centre), `arm_abduction=0.9` (rad of the stance-side shoulder roll on one
/// foot).
#[pyclass(module = "floatbase._floatbase", name = "BalanceTask")]
pub struct BalanceTask {
    task: tasks::BalanceTask,
    m: Model,
}

#[pymethods]
impl BalanceTask {
    #[new]
    #[pyo3(signature = (model, q0, **params))]
    fn new(model: PyRef<'_, Model>, q0: &Bound<'_, PyAny>, params: Option<&Bound<'_, PyDict>>) -> PyResult<BalanceTask> {
        let q0 = model.config(q0, "q0")?;
        let (p, _) = parse_kwargs(model.py(), "BalanceTask", params, true, false)?;
        let m = Model::build(model.model.clone(), model.source.clone());
        check_nao_task(&m)?;
        let core = &m.model;
        let task = guard(|| tasks::BalanceTask::new(core, q0.slice(), p))?.map_err(|e| PyValueError::new_err(format!("model: {e}")))?;
        Ok(BalanceTask { task, m })
    }

    /// Total duration (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.task.duration()
    }
    /// The parameters, as the keyword arguments that rebuild them.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        params_dict(py, &self.task.params)
    }
    /// The phases in order, `[(name, start, duration)]`.
    #[getter]
    fn phases<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        segments_list(py, &self.task.params)
    }
    /// The COG at `q0`, (3,).
    #[getter]
    fn initial_com<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.task.initial_com().as_slice())
    }
    /// The COG target over a stance foot ("left" or "right"), (3,).
    fn stance_com<'py>(&self, py: Python<'py>, side: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let s = side_arg(side, "side")?;
        Ok(PyArray1::from_slice(py, self.task.stance_com(s).as_slice()))
    }
    /// `(phase name, time spent in it)` at time `t`.
    fn phase_at(&self, #[pyo3(from_py_with = crate::args::t_number)] t: f64) -> PyResult<(String, f64)> {
        if !t.is_finite() {
            return err("t must be finite");
        }
        let (p, tp) = self.task.phase_at(t);
        Ok((p.name(), tp))
    }

    /// What the task asks for at time `t` given the controller's desired configuration `q_des` (read when
    /// a lift begins): a dict with `phase` (name) and the keyword arguments of
    /// `BalanceController.compute`: `com`, `com_vel`, `contacts` ({"l_sole": bool, "r_sole": bool}),
    /// `joints` ({name: (position, velocity)}), `frames` ({name: {position, rotation, velocity, ...}}).
    /// Call it once per tick, in time order (a lift remembers where it began).
    fn targets<'py>(&mut self, py: Python<'py>, #[pyo3(from_py_with = crate::args::t_number)] t: f64, q_des: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        if !t.is_finite() {
            return err("t must be finite");
        }
        let q = self.m.config(q_des, "q_des")?;
        let (task, model) = (&mut self.task, &self.m.model);
        let (phase, tg, flags) = guard(|| task.targets(model, t, q.slice()))?;
        let d = PyDict::new(py);
        d.set_item("phase", phase.name())?;
        d.set_item("com", PyArray1::from_slice(py, tg.com.as_slice()))?;
        d.set_item("com_vel", PyArray1::from_slice(py, tg.com_vel.as_slice()))?;
        let c = PyDict::new(py);
        c.set_item("l_sole", flags[0])?;
        c.set_item("r_sole", flags[1])?;
        d.set_item("contacts", c)?;
        let j = PyDict::new(py);
        for &(dof, pos, vel) in &tg.joints {
            j.set_item(joint_name_of_dof(model, dof), (pos, vel))?;
        }
        d.set_item("joints", j)?;
        let f = PyDict::new(py);
        for row in &tg.frames {
            let (name, spec) = frame_row_dict(py, model, row)?;
            f.set_item(name, spec)?;
        }
        d.set_item("frames", f)?;
        Ok(d)
    }
}

// ---------------------------------------------------------------------------------------------------------
// Whole runs
// ---------------------------------------------------------------------------------------------------------

fn flat3(it: impl Iterator<Item = Vec3>) -> Vec<f64> {
    it.flat_map(|v| [v.x, v.y, v.z]).collect()
}

/// Runs the balance task in `sim` with the balance controller (SL's `balance_task.cpp` on the simulated
/// NAO) and returns its report (a dict). `reset=True` first puts the robot standing at rest
/// (`sim.reset()`); `log_every` ticks per sample; the other keyword arguments are the task's parameters
/// (as `BalanceTask`) and the controller's gains (as `BalanceController`). The GIL is released during the
/// run.
///
/// The report: `completed`, `failure` (None or why), `duration` (s, planned), `single_support_time` (2,)
/// (s with exactly one sole loaded: left, right), `min_com_margin` (m, COG ground projection to the
/// support polygon's edge, > 0 inside), `max_stance_slip` (m), `max_torque_ratio` (max |τ|/limit),
/// `max_com_error` (m), `params`, `gains`, `phases` ([(name, start, duration)]), `dt`, `log_every`,
/// `joint_names` and `effort_limits` (nu,) of the torques, and `samples`: `time` (N,), `phase` (N names),
/// `phase_code` (N,), `com`, `com_target` (N, 3), `com_margin` (N,), `support` (N arrays (M, 2), the
/// convex hull of the loaded contact points, counter-clockwise), `sole_force` (N, 2) normal force on
/// each sole, `tau` (N, nu), `soles` (N, 2, 3) sole frame positions, `q` (N, nq).
#[pyfunction]
#[pyo3(signature = (sim, log_every = None, *, reset = true, **kwargs))]
fn run_balance_task<'py>(py: Python<'py>, mut sim: PyRefMut<'py, Sim>, log_every: Option<&Bound<'py, PyAny>>, #[pyo3(from_py_with = crate::args::reset_bool)] reset: bool, kwargs: Option<&Bound<'py, PyDict>>) -> PyResult<Bound<'py, PyDict>> {
    let every = match present(log_every) {
        Some(x) => int_arg(x, "log_every")?,
        None => 10,
    };
    if every < 1 {
        return err(format!("log_every must be >= 1, got {every}"));
    }
    let every = every as usize;
    let (params, gains) = parse_kwargs(py, "run_balance_task", kwargs, true, true)?;
    {
        let core = sim.core_mut();
        let model = core.model();
        for f in ["l_sole", "r_sole", "LFsrFL_frame", "RFsrFL_frame"] {
            if model.frame_id(f).is_err() {
                return err(format!("the balance task needs the NAO (its soles and foot force sensors): the model has no frame '{f}'"));
            }
        }
    }
    let core = sim.core_mut();
    let p2 = params.clone();
    let report = py
        .detach(|| {
            guard(|| {
                if reset {
                    core.reset_standing().map_err(|e| floatbase::ModelError::Invalid(e.to_string()))?;
                }
                tasks::run_balance_task(core, p2, gains, every)
            })
        })?
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let core = sim.core_mut();
    let model = core.model();
    let acts: Vec<usize> = core.actuated_dofs().to_vec();
    let out = PyDict::new(py);
    out.set_item("completed", report.completed)?;
    out.set_item("failure", report.failure.clone())?;
    out.set_item("duration", report.duration)?;
    out.set_item("single_support_time", PyArray1::from_slice(py, &report.single_support_time))?;
    out.set_item("min_com_margin", report.min_com_margin)?;
    out.set_item("max_stance_slip", report.max_stance_slip)?;
    out.set_item("max_torque_ratio", report.max_torque_ratio)?;
    out.set_item("max_com_error", report.max_com_error)?;
    out.set_item("params", params_dict(py, &params)?)?;
    out.set_item("gains", gains_dict(py, &gains)?)?;
    out.set_item("phases", segments_list(py, &params)?)?;
    out.set_item("dt", core.options().dt)?;
    out.set_item("log_every", every)?;
    out.set_item("joint_names", acts.iter().map(|&k| joint_name_of_dof(model, k)).collect::<Vec<_>>())?;
    out.set_item("effort_limits", PyArray1::from_vec(py, acts.iter().map(|&k| model.effort_limit[k]).collect()))?;
    let s = &report.samples;
    let n = s.len();
    let nu = acts.len();
    let nq = model.nq;
    let samples = PyDict::new(py);
    samples.set_item("time", PyArray1::from_vec(py, s.iter().map(|x| x.time).collect()))?;
    samples.set_item("phase", s.iter().map(|x| x.phase.name()).collect::<Vec<_>>())?;
    samples.set_item("phase_code", PyArray1::from_vec(py, s.iter().map(|x| x.phase.code() as i64).collect()))?;
    samples.set_item("com", PyArray1::from_vec(py, flat3(s.iter().map(|x| x.com))).reshape([n, 3])?)?;
    samples.set_item("com_target", PyArray1::from_vec(py, flat3(s.iter().map(|x| x.com_target))).reshape([n, 3])?)?;
    samples.set_item("com_margin", PyArray1::from_vec(py, s.iter().map(|x| x.com_margin).collect()))?;
    let support = PyList::empty(py);
    for x in s {
        let m = x.support.len();
        support.append(PyArray1::from_vec(py, x.support.iter().flat_map(|p| [p[0], p[1]]).collect()).reshape([m, 2])?)?;
    }
    samples.set_item("support", support)?;
    samples.set_item("sole_force", PyArray1::from_vec(py, s.iter().flat_map(|x| x.sole_force).collect()).reshape([n, 2])?)?;
    samples.set_item("tau", PyArray1::from_vec(py, s.iter().flat_map(|x| x.tau.iter().copied()).collect()).reshape([n, nu])?)?;
    samples.set_item("soles", PyArray1::from_vec(py, flat3(s.iter().flat_map(|x| x.soles))).reshape([n, 2, 3])?)?;
    samples.set_item("q", PyArray1::from_vec(py, s.iter().flat_map(|x| x.q.iter().copied()).collect()).reshape([n, nq])?)?;
    out.set_item("samples", samples)?;
    Ok(out)
}

fn stance_arg(obj: &Bound<'_, PyAny>) -> PyResult<Stance> {
    let s = string(obj, "stance")?;
    match s.to_ascii_lowercase().as_str() {
        "double" | "double_support" => Ok(Stance::DoubleSupport),
        "single" | "single_support" => Ok(Stance::SingleSupport),
        _ => err(format!("stance must be 'double' or 'single', got '{s}'")),
    }
}

fn push_setup(py: Python<'_>, callable: &str, options: Option<&Bound<'_, PyAny>>, gains: Option<&Bound<'_, PyDict>>) -> PyResult<(SimOptions, BalanceGains)> {
    let o = match options.filter(|o| !o.is_none()) {
        None => options_from_dict(py, None)?,
        Some(o) => {
            let d = o.cast::<PyDict>().map_err(|_| PyValueError::new_err("options must be a dict of Sim keyword options (e.g. sim.options)"))?;
            options_from_dict(py, Some(d)).map_err(|e| PyValueError::new_err(format!("options: {}", e.value(o.py()))))?
        }
    };
    let (_, g) = parse_kwargs(py, callable, gains, false, true)?;
    Ok((o, g))
}

/// `stepping=True` is for double support.
fn stepping_arg(stance: Stance, stepping: bool) -> PyResult<()> {
    if stepping && stance != Stance::DoubleSupport {
        return err("stepping=True needs stance=\"double\" (the stepping law starts from double support)");
    }
    Ok(())
}

/// Whether the NAO under the balance controller stays up after a torso push: `impulse` (3,) N·s (world)
/// spread over `duration` s, then `horizon` s to stay up. `stance="double"`: standing, pushed 1 s in;
/// `"single"`: on the left foot in the balance task, pushed 2 s into the one-foot balance. `options`: a
/// dict of `Sim` options (default: the defaults); `stepping=True` adds the capture-point stepping law
/// (double support only; a step when the capture point leaves the feet); the other keyword arguments are
/// the controller's gains. The GIL is released during the trial.
#[pyfunction]
#[pyo3(signature = (stance, impulse, duration = 0.1, horizon = 3.0, *, options = None, stepping = false, **gains))]
fn push_survives(
    py: Python<'_>,
    stance: &Bound<'_, PyAny>,
    impulse: &Bound<'_, PyAny>,
    duration: f64,
    horizon: f64,
    options: Option<&Bound<'_, PyAny>>,
    #[pyo3(from_py_with = crate::args::stepping_bool)] stepping: bool,
    gains: Option<&Bound<'_, PyDict>>,
) -> PyResult<bool> {
    let stance = stance_arg(stance)?;
    let j = vec3(impulse, "impulse")?;
    if !(duration.is_finite() && (0.0..=10.0).contains(&duration)) {
        return err(format!("duration must be in [0, 10] s, got {}", num(duration)));
    }
    if !(horizon.is_finite() && (0.0..=60.0).contains(&horizon)) {
        return err(format!("horizon must be in [0, 60] s, got {}", num(horizon)));
    }
    stepping_arg(stance, stepping)?;
    let (o, g) = push_setup(py, "push_survives", options, gains)?;
    let trial = PushTrial { stance, impulse: j, duration, horizon };
    py.detach(|| guard(|| tasks::survives_with(&o, g, &trial, stepping)))?.map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The largest torso push impulse (N·s, 0.1 s long) survived along the horizontal direction
/// `direction` (rad from +x, counter-clockwise), by bisection over `[0, high]` to `tolerance` (3 s to stay
/// up after each push). `stance`, `options`, `stepping` and the gains as `push_survives`. The GIL is
/// released.
#[pyfunction]
#[pyo3(signature = (stance, direction, high = 4.0, tolerance = 0.02, *, options = None, stepping = false, **gains))]
fn largest_survived_impulse(
    py: Python<'_>,
    stance: &Bound<'_, PyAny>,
    direction: f64,
    high: f64,
    tolerance: f64,
    options: Option<&Bound<'_, PyAny>>,
    #[pyo3(from_py_with = crate::args::stepping_bool)] stepping: bool,
    gains: Option<&Bound<'_, PyDict>>,
) -> PyResult<f64> {
    let stance = stance_arg(stance)?;
    if !direction.is_finite() {
        return err("direction must be finite (radians)");
    }
    if !(high.is_finite() && high > 0.0 && high <= 1000.0) {
        return err(format!("high must be in (0, 1000] N·s, got {}", num(high)));
    }
    if !(tolerance.is_finite() && tolerance > 0.0 && tolerance < high) {
        return err(format!("tolerance must be in (0, high), got {}", num(tolerance)));
    }
    if high / tolerance > 1e6 {
        return err("tolerance is too small for high (more than 20 bisection steps)");
    }
    stepping_arg(stance, stepping)?;
    let (o, g) = push_setup(py, "largest_survived_impulse", options, gains)?;
    py.detach(|| guard(|| tasks::largest_survived_impulse_with(&o, g, stance, direction, high, tolerance, stepping)))?.map_err(|e| PyValueError::new_err(e.to_string()))
}

// ---------------------------------------------------------------------------------------------------------
// The support polygon's geometry (the core's, for the Python plots and the renderer)
// ---------------------------------------------------------------------------------------------------------

/// Points `(n, 2)` (or `(n, k)`, k >= 2: the first two columns, e.g. contact points on the ground) as x, y.
fn planar_points(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<[f64; 2]>> {
    let py = obj.py();
    let array = NP_ASCONTIGUOUS.import(py, "numpy", "ascontiguousarray")?;
    let f64_ = NP_FLOAT64.import(py, "numpy", "float64")?;
    let conv = array.call1((obj, f64_)).map_err(|e| PyValueError::new_err(format!("{name} must be an array of float64 numbers of shape (n, 2): {e}")))?;
    let a = conv.cast_into::<PyArrayDyn<f64>>().map_err(|_| PyValueError::new_err(format!("{name} must be a float64 array of shape (n, 2)")))?;
    let shape = a.shape().to_vec();
    let cols = match shape[..] {
        [0] => return Ok(Vec::new()),
        [_, c] if c >= 2 => c,
        _ => return err(format!("{name} must have shape (n, 2), got {}", super::shape_str(&shape))),
    };
    let v = a.to_vec().map_err(|_| PyValueError::new_err(format!("{name}: could not read the array")))?;
    if !v.iter().all(|x| x.is_finite()) {
        return err(format!("{name} contains NaN or inf"));
    }
    Ok(v.chunks(cols).map(|r| [r[0], r[1]]).collect())
}

fn points_out<'py>(py: Python<'py>, p: &[[f64; 2]]) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_vec(py, p.iter().flat_map(|x| *x).collect()).reshape([p.len(), 2])?.into_any())
}

/// The convex hull of points in the plane, counter-clockwise, `(m, 2)` (Andrew's monotone chain; the
/// core's, which the support polygons of `run_balance_task` and the environments use): `points` `(n, 2)`
/// (or `(n, k)`: the first two columns). Fewer than 3 distinct points come back sorted (a point or an
/// edge); collinear points on an edge are dropped.
#[pyfunction]
pub(crate) fn convex_hull<'py>(py: Python<'py>, points: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let p = planar_points(points, "points")?;
    points_out(py, &tasks::convex_hull(p))
}

/// Signed distance (m) from `point` (2,) to the edge of the counter-clockwise convex `polygon` `(m, 2)`
/// (as `convex_hull` returns it): > 0 inside; `-inf` for fewer than 3 vertices (no support).
#[pyfunction]
fn polygon_margin(polygon: &Bound<'_, PyAny>, point: &Bound<'_, PyAny>) -> PyResult<f64> {
    let h = planar_points(polygon, "polygon")?;
    let x = vector(point, "point", 2)?;
    let x = x.slice();
    Ok(tasks::polygon_margin(&h, [x[0], x[1]]))
}

// ---------------------------------------------------------------------------------------------------------
// Collision geometry (Model.geometries, Model.geometry_placements)
// ---------------------------------------------------------------------------------------------------------

/// The model's collision shapes: a list of dicts `{name, shape ("box" | "sphere" | "capsule" |
/// "cylinder"), size, joint, placement}`; `size` is the box's half extents (3,), the sphere's (radius,),
/// the capsule's or cylinder's (radius, half_length) (along its local z); `placement` 4x4 in the joint's
/// frame.
pub(crate) fn geometries<'py>(py: Python<'py>, m: &Model) -> PyResult<Bound<'py, PyList>> {
    let out = PyList::empty(py);
    for g in &m.model.geometries {
        let d = PyDict::new(py);
        let (kind, size): (&str, Vec<f64>) = match g.shape {
            Shape::Box { half_extents } => ("box", half_extents.as_slice().to_vec()),
            Shape::Sphere { radius } => ("sphere", vec![radius]),
            Shape::Capsule { radius, half_length } => ("capsule", vec![radius, half_length]),
            Shape::Cylinder { radius, half_length } => ("cylinder", vec![radius, half_length]),
        };
        d.set_item("name", &g.name)?;
        d.set_item("shape", kind)?;
        d.set_item("size", PyArray1::from_vec(py, size))?;
        d.set_item("joint", &m.model.joints[g.parent_joint].name)?;
        d.set_item("placement", homogeneous_out(py, &g.placement))?;
        out.append(d)?;
    }
    Ok(out)
}

/// World poses of the collision shapes at `q` (forward kinematics), `(ngeometries, 4, 4)`, in the order
/// of `Model.geometries`.
pub(crate) fn geometry_placements<'py>(py: Python<'py>, m: &mut Model, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray3<f64>>> {
    let q = m.config(q, "q")?;
    let poses: Vec<SE3> = m.guarded(|model, data| {
        forward_kinematics(model, data, q.slice());
        model.geometries.iter().map(|g| data.o_m_i[g.parent_joint].compose(&g.placement)).collect()
    })?;
    let n = poses.len();
    // SAFETY: all n * 16 elements are written.
    unsafe {
        let out = PyArray3::<f64>::new(py, [n, 4, 4], false);
        let dst = std::slice::from_raw_parts_mut(out.data(), n * 16);
        for (k, p) in poses.iter().enumerate() {
            write_homogeneous(&mut dst[16 * k..16 * k + 16], p);
        }
        Ok(out)
    }
}
