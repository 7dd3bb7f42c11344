//! Controllers and plants the caller steps: `SteppedController`, `SteppedPlant`,
//! `BatchPlant`, `BatchController`. Only conversion here; the steps, the owned data
//! and the batch engine are `fmwr_core::stepping`'s.

use crate::convert::{controller_of, params_of, reference_of, scenario_of, OwnedScenario};
use crate::errors::{to_py, value_error};
use fmwr_core::checkpoint::{Checkpoint, Reader, Writer};
use fmwr_core::controller::{Controller, StepInfo};
use fmwr_core::reference::RefSample;
use fmwr_core::scenario::{all_finite_bounded, StepDetail};
use fmwr_core::stepping::{BatchController, BatchPlant, OwnedController, OwnedPlant};
use fmwr_core::{Error, State, Vec3, Wheels};
use numpy::ndarray::{Array2, Array3};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyReadonlyArray3, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList, PyTuple};

/// `n` finite numbers from a float64 array (fast) or any sequence of numbers.
fn fixed<const N: usize>(v: &Bound<'_, PyAny>, name: &str, what: &str) -> PyResult<[f64; N]> {
    let mut out = [0.0; N];
    // A float64 array: read by copy (no borrow to take), the common case of a loop.
    if let Ok(a) = v.cast::<PyArray1<f64>>() {
        if a.len() != N {
            return Err(value_error(format!(
                "{name} must have shape ({N},) = {what} (got {} entries)",
                a.len()
            )));
        }
        match a.to_vec() {
            Ok(xs) => out.copy_from_slice(&xs),
            // not contiguous (a strided view): element by element
            Err(_) => {
                for (i, o) in out.iter_mut().enumerate() {
                    *o = a.get_owned([i]).unwrap_or(f64::NAN);
                }
            }
        }
    } else {
        let xs: Vec<f64> = v
            .extract()
            .map_err(|_| value_error(format!("{name} must be {N} real numbers {what}")))?;
        if xs.len() != N {
            return Err(value_error(format!(
                "{name} must have shape ({N},) = {what} (got {} entries)",
                xs.len()
            )));
        }
        out.copy_from_slice(&xs);
    }
    if out.iter().any(|x| !x.is_finite()) {
        return Err(value_error(format!(
            "{name} must be finite (got NaN or inf)"
        )));
    }
    Ok(out)
}

fn finite_time(t: f64) -> PyResult<f64> {
    if t.is_finite() {
        Ok(t)
    } else {
        Err(value_error(format!(
            "t must be a finite time in s (got {t})"
        )))
    }
}

/// A time argument: a finite real number (s).
fn time_arg(t: &Bound<'_, PyAny>) -> PyResult<f64> {
    // not a one-element array either, which NumPy < 2.3 would read as a float
    let v: f64 = (if t.len().is_ok() {
        None
    } else {
        t.extract().ok()
    })
    .ok_or_else(|| value_error(format!("t must be a finite time in s (got {t})")))?;
    finite_time(v)
}

/// A step argument: finite and > 0 (s).
fn dt_arg(dt: &Bound<'_, PyAny>) -> PyResult<f64> {
    match dt.extract::<f64>() {
        Ok(v)
            if v.is_finite()
                && v > 0.0
                && !dt.is_instance_of::<pyo3::types::PyBool>()
                && dt.len().is_err() =>
        {
            Ok(v)
        }
        _ => Err(value_error(format!(
            "dt must be finite and > 0 s (got {dt})"
        ))),
    }
}

/// A seed argument: an integer in [0, 2**64), not a bool.
pub fn seed_arg(seed: &Bound<'_, PyAny>, name: &str) -> PyResult<u64> {
    if seed.is_instance_of::<pyo3::types::PyBool>() {
        return Err(value_error(format!(
            "{name} must be an integer in [0, 2**64) (got {seed})"
        )));
    }
    seed.call_method0("__index__")
        .and_then(|i| i.extract::<u64>())
        .map_err(|_| {
            value_error(format!(
                "{name} must be an integer in [0, 2**64) (got {seed})"
            ))
        })
}

/// A dict, or an fmwr object that makes one (`Scenario`, `Controller`, `Circle`,
/// `Trajectory`, `RobotParams`: their `to_dict()`).
fn dict_arg<'py>(v: &Bound<'py, PyAny>, name: &str) -> PyResult<Bound<'py, PyDict>> {
    if let Ok(d) = v.cast::<PyDict>() {
        return d.copy();
    }
    if v.hasattr("to_dict")? {
        let d = v.call_method0("to_dict")?;
        return d
            .cast_into::<PyDict>()
            .map_err(|_| value_error(format!("{name}.to_dict() must return a dict")));
    }
    Err(value_error(format!(
        "{name} must be an fmwr object with to_dict() or its dict (got {})",
        v.get_type().name()?
    )))
}

/// A float64 vector for Python.
type Arr1<'py> = Bound<'py, PyArray1<f64>>;
/// The robots of a batch step that failed: `(index, error kind, message, t)`.
type Failures = Vec<(usize, &'static str, String, f64)>;
/// Failures of a rollout: also the step each robot failed at.
type RolloutFailures = Vec<(usize, &'static str, String, f64, usize)>;

fn array1<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// What one controller step produced (a copy; arrays are made when read).
#[pyclass(module = "fmwr._fmwr", frozen)]
pub struct StepBreakdown {
    info: StepInfo,
}

#[pymethods]
impl StepBreakdown {
    /// ``(4,)`` wheel torques commanded (N·m), after saturation.
    #[getter]
    fn tau<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.info.tau.as_slice())
    }
    /// ``(3,)`` feed-forward ``M0 q̈r`` as a generalised force (N, N, N·m).
    #[getter]
    fn F_ff<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.info.F_ff.as_slice())
    }
    /// ``(3,)`` RL policy ``B û`` (the PD feedback for ``computed_torque``).
    #[getter]
    fn F_rl<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.info.F_rl.as_slice())
    }
    /// ``(3,)`` RISE term χ (0 without RISE).
    #[getter]
    fn chi<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.info.chi.as_slice())
    }
    /// ``(6,)`` tracking error ``e = x − xr``.
    #[getter]
    fn e<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.info.e.as_slice())
    }
    /// Bellman error δ before the update (0 without a critic).
    #[getter]
    fn bellman(&self) -> f64 {
        self.info.bellman
    }
    /// The admissibility guard refused this step's actor update.
    #[getter]
    fn guard_rejected(&self) -> bool {
        self.info.guard_rejected
    }
    fn __repr__(&self) -> String {
        let t = self.info.tau;
        format!(
            "StepBreakdown(tau=[{:.4}, {:.4}, {:.4}, {:.4}], bellman={:.4e}, guard_rejected={})",
            t[0], t[1], t[2], t[3], self.info.bellman, self.info.guard_rejected
        )
    }
}

/// The configuration a stepped object was built from (what pickling rebuilds it with).
struct Config {
    args: Py<PyTuple>,
}

impl Config {
    fn new(py: Python<'_>, items: Vec<Bound<'_, PyAny>>) -> PyResult<Self> {
        Ok(Self {
            args: PyTuple::new(py, items)?.unbind(),
        })
    }
}

/// A controller stepped by the caller (see ``fmwr.Controller.build``).
#[pyclass(module = "fmwr._fmwr")]
pub struct SteppedController {
    ctrl: OwnedController,
    dt: f64,
    steps: u64,
    last: Option<StepInfo>,
    has_weights: bool,
    config: Config,
}

impl SteppedController {
    fn checked(&mut self, t: f64, info: StepInfo) -> PyResult<StepInfo> {
        let diverged = |quantity| Error::Diverged {
            t,
            step: self.steps as usize,
            quantity,
        };
        if !all_finite_bounded(info.tau.as_slice()) {
            return Err(to_py(diverged("wheel torque")));
        }
        if let Some((wc, wa)) = self.ctrl.controller().weights() {
            if !(all_finite_bounded(wc.as_slice()) && all_finite_bounded(wa.as_slice())) {
                return Err(to_py(diverged("critic/actor weights")));
            }
        }
        self.steps += 1;
        self.last = Some(info);
        Ok(info)
    }
}

#[pymethods]
impl SteppedController {
    /// Build from a controller dict, a reference dict, robot parameters, the step
    /// ``dt`` (s) and the seed of the extrapolation points.
    #[new]
    #[pyo3(signature = (controller, reference, params, dt, seed = None))]
    fn new(
        py: Python<'_>,
        controller: &Bound<'_, PyAny>,
        reference: &Bound<'_, PyAny>,
        params: &Bound<'_, PyAny>,
        dt: &Bound<'_, PyAny>,
        seed: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let dt = dt_arg(dt)?;
        let seed = seed.map(|s| seed_arg(s, "seed")).transpose()?.unwrap_or(0);
        let controller = dict_arg(controller, "controller")?;
        let reference = dict_arg(reference, "reference")?;
        let params = dict_arg(params, "params")?;
        let spec = controller_of(&controller, seed)?;
        let (r, trajectory) = reference_of(&reference)?;
        let p = params_of(&params)?;
        if let Some(tr) = &trajectory {
            tr.view()
                .check_torque_limit(&p, spec.torque_limit)
                .map_err(to_py)?;
        }
        let ctrl = spec.build(r, &p, dt).map_err(to_py)?;
        let has_weights = ctrl.weights().is_some();
        Ok(Self {
            ctrl: OwnedController::from_parts(ctrl, trajectory),
            dt,
            steps: 0,
            last: None,
            has_weights,
            config: Config::new(
                py,
                vec![
                    controller.into_any(),
                    reference.into_any(),
                    params.into_any(),
                    dt.into_pyobject(py)?.into_any(),
                    seed.into_pyobject(py)?.into_any(),
                ],
            )?,
        })
    }

    /// One control step at time ``t`` (s) from the measured state ``x``
    /// (``(6,)``: x, y, φ, ẋ, ẏ, φ̇, inertial frame); returns the ``(4,)`` wheel torques
    /// (N·m, fmwr's wheel order). With ``q_r``, ``dq_r``, ``ddq_r`` (``(3,)`` each) the
    /// reference sample is the caller's instead of the controller's own. ``applied``
    /// (``(4,)``, N·m): what the actuators accepted of the previous step's command (the
    /// command cut by their limits), for the anti-windup and the learning laws.
    #[pyo3(signature = (t, x, q_r = None, dq_r = None, ddq_r = None, applied = None))]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        x: &Bound<'py, PyAny>,
        q_r: Option<&Bound<'py, PyAny>>,
        dq_r: Option<&Bound<'py, PyAny>>,
        ddq_r: Option<&Bound<'py, PyAny>>,
        applied: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let t = time_arg(t)?;
        let x = State::from(fixed::<6>(x, "x", "[x, y, phi, xdot, ydot, phidot]")?);
        if let Some(a) = applied {
            let a = Wheels::from(fixed::<4>(a, "applied", "wheel torques in N·m")?);
            self.ctrl.set_applied(&a);
        }
        let info = match (q_r, dq_r, ddq_r) {
            (None, None, None) => self.ctrl.step(t, &x),
            (Some(q), Some(qd), Some(qdd)) => {
                let r = RefSample {
                    q: Vec3::from(fixed::<3>(q, "q_r", "[x_r, y_r, phi_r]")?),
                    qd: Vec3::from(fixed::<3>(qd, "dq_r", "the reference velocity")?),
                    qdd: Vec3::from(fixed::<3>(qdd, "ddq_r", "the reference acceleration")?),
                };
                self.ctrl.step_with_reference(t, &x, &r)
            }
            _ => {
                return Err(value_error(
                    "q_r, dq_r and ddq_r go together: give all three or none",
                ))
            }
        };
        let info = self.checked(t, info)?;
        Ok(array1(py, info.tau.as_slice()))
    }

    /// The breakdown of the last step (None before the first).
    #[getter]
    fn last(&self) -> Option<StepBreakdown> {
        self.last.map(|info| StepBreakdown { info })
    }

    /// ``(Wc, Wa)``, the current critic and actor weights (``(21,)`` each), or None.
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> Option<(Arr1<'py>, Arr1<'py>)> {
        self.ctrl
            .controller()
            .weights()
            .map(|(c, a)| (array1(py, c.as_slice()), array1(py, a.as_slice())))
    }

    /// Holds critic and actor weights.
    #[getter]
    fn has_weights(&self) -> bool {
        self.has_weights
    }

    /// The reference sample ``(q_r, dq_r, ddq_r)`` the controller tracks at ``t`` (``(3,)`` each).
    fn reference_at<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
    ) -> PyResult<(Arr1<'py>, Arr1<'py>, Arr1<'py>)> {
        let r = self.ctrl.reference_at(time_arg(t)?);
        Ok((
            array1(py, r.q.as_slice()),
            array1(py, r.qd.as_slice()),
            array1(py, r.qdd.as_slice()),
        ))
    }

    /// Control step (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.dt
    }

    /// Steps taken since the last reset.
    #[getter]
    fn steps(&self) -> u64 {
        self.steps
    }

    /// Back to the initial internal state (RISE integral, weights, Γ, random points).
    fn reset(&mut self) {
        self.ctrl.reset();
        self.steps = 0;
        self.last = None;
    }

    /// The running state as bytes (a checkpoint; see ``set_state``).
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        let mut w = Writer::new();
        w.tag("fmwr.SteppedController");
        w.u64(self.steps);
        self.ctrl.save(&mut w);
        PyBytes::new(py, &w.finish())
    }

    /// Restore a checkpoint of ``state()`` made by a controller built the same way.
    fn set_state(&mut self, state: &[u8]) -> PyResult<()> {
        let mut trial = self.ctrl.clone();
        let mut r = Reader::new(state);
        let steps = (|| {
            r.tag("fmwr.SteppedController")?;
            let steps = r.u64()?;
            trial.load(&mut r)?;
            Ok::<u64, Error>(steps)
        })()
        .map_err(to_py)?;
        r.finish().map_err(to_py)?;
        self.ctrl = trial;
        self.steps = steps;
        self.last = None;
        Ok(())
    }

    /// The arguments it was built from: ``(controller, reference, params, dt, seed)``.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> Bound<'py, PyTuple> {
        self.config.args.bind(py).clone()
    }

    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>, Bound<'py, PyBytes>)> {
        let py = slf.py();
        let me = slf.borrow();
        Ok((
            slf.get_type().into_any(),
            me.config.args.bind(py).clone(),
            me.state(py),
        ))
    }

    fn __setstate__(&mut self, state: &[u8]) -> PyResult<()> {
        self.set_state(state)
    }
}

fn detail_dict<'py>(py: Python<'py>, d: &StepDetail) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("loads", array1(py, d.loads.as_slice()))?;
    out.set_item("slip", array1(py, d.slip.as_slice()))?;
    out.set_item("tau_eff", array1(py, d.tau_eff.as_slice()))?;
    out.set_item("d_true", array1(py, d.d_true.as_slice()))?;
    out.set_item("noise", array1(py, d.noise.as_slice()))?;
    out.set_item("com", array1(py, d.com.as_slice()))?;
    out.set_item("mass", d.mass)?;
    out.set_item("tau_applied", array1(py, d.tau_applied.as_slice()))?;
    Ok(out)
}

/// The full plant of a scenario stepped by the caller (see ``fmwr.Scenario.plant``).
#[pyclass(module = "fmwr._fmwr")]
pub struct SteppedPlant {
    plant: OwnedPlant,
    config: Config,
}

#[pymethods]
impl SteppedPlant {
    /// The plant of a scenario dict, its noise seeded by ``seed``.
    #[new]
    #[pyo3(signature = (scenario, seed = None))]
    fn new(
        py: Python<'_>,
        scenario: &Bound<'_, PyAny>,
        seed: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let seed = seed.map(|s| seed_arg(s, "seed")).transpose()?.unwrap_or(0);
        let scenario = dict_arg(scenario, "scenario")?;
        let owned = scenario_of(&scenario)?;
        Ok(Self {
            plant: OwnedPlant::new(owned, seed).map_err(to_py)?,
            config: Config::new(
                py,
                vec![scenario.into_any(), seed.into_pyobject(py)?.into_any()],
            )?,
        })
    }

    /// Advance one step of ``dt`` with the ``(4,)`` wheel torques ``tau`` (N·m, fmwr's
    /// order) held; returns the new ``(6,)`` state. After an error, ``reset`` first.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let tau = Wheels::from(fixed::<4>(tau, "tau", "wheel torques in N·m")?);
        let x = self.plant.step(&tau).map_err(to_py)?;
        Ok(array1(py, x.as_slice()))
    }

    /// What the actuators accepted of the last step's command (``(4,)``, N·m: the
    /// command cut by their limits, before the lag) — give it to the controller's next
    /// ``step(..., applied=...)``.
    #[getter]
    fn accepted<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.plant.state().accepted().as_slice())
    }

    /// The torque the actuators applied over the last step (``(4,)``, N·m).
    #[getter]
    fn applied<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.plant.state().applied().as_slice())
    }

    /// Time ``t = k·dt`` (s).
    #[getter]
    fn t(&self) -> f64 {
        self.plant.t()
    }

    /// Steps taken since the last reset.
    #[getter]
    fn k(&self) -> usize {
        self.plant.state().k()
    }

    /// The ``(6,)`` state at ``t``.
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.plant.x().as_slice())
    }

    /// The seed of the noise (of the last reset).
    #[getter]
    fn seed(&self) -> u64 {
        self.plant.state().seed()
    }

    /// What the last step saw at its start, as a dict of arrays: ``loads`` (N),
    /// ``slip``, ``tau_eff`` (N·m), ``d_true`` (N, N, N·m), ``noise`` (N·m), ``com``
    /// (m), ``mass`` (kg). None before the first step.
    fn last_detail<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.plant
            .last_detail()
            .map(|d| detail_dict(py, &d))
            .transpose()
    }

    /// Back to ``t = 0`` and ``x0``, the noise seeded by ``seed`` (None: the same seed).
    #[pyo3(signature = (seed = None))]
    fn reset(&mut self, seed: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let seed = match seed {
            Some(s) => seed_arg(s, "seed")?,
            None => self.plant.state().seed(),
        };
        self.plant.reset(seed).map_err(to_py)
    }

    /// The running state as bytes (a checkpoint; see ``set_state``).
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        let mut w = Writer::new();
        w.tag("fmwr.SteppedPlant");
        self.plant.save(&mut w);
        PyBytes::new(py, &w.finish())
    }

    /// Restore a checkpoint of ``state()`` made by a plant of the same scenario.
    fn set_state(&mut self, state: &[u8]) -> PyResult<()> {
        let mut trial = self.plant.clone();
        let mut r = Reader::new(state);
        (|| {
            r.tag("fmwr.SteppedPlant")?;
            trial.load(&mut r)
        })()
        .map_err(to_py)?;
        r.finish().map_err(to_py)?;
        self.plant = trial;
        Ok(())
    }

    /// The arguments it was built from: ``(scenario, seed)``.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> Bound<'py, PyTuple> {
        self.config.args.bind(py).clone()
    }

    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>, Bound<'py, PyBytes>)> {
        let py = slf.py();
        let me = slf.borrow();
        Ok((
            slf.get_type().into_any(),
            me.config.args.bind(py).clone(),
            me.state(py),
        ))
    }

    fn __setstate__(&mut self, state: &[u8]) -> PyResult<()> {
        self.set_state(state)
    }
}

/// Convert each distinct dict of `items` once (a batch often repeats one scenario).
fn convert_each<T: Clone>(
    items: &Bound<'_, PyList>,
    what: &str,
    convert: impl Fn(&Bound<'_, PyDict>) -> PyResult<T>,
) -> PyResult<Vec<T>> {
    let mut out: Vec<T> = Vec::with_capacity(items.len());
    let mut seen: Vec<(*mut pyo3::ffi::PyObject, usize)> = Vec::new();
    for (i, it) in items.iter().enumerate() {
        let ptr = it.as_ptr();
        if let Some((_, j)) = seen.iter().find(|(p, _)| *p == ptr) {
            let v = out[*j].clone();
            out.push(v);
            continue;
        }
        let d = dict_arg(&it, &format!("{what}[{i}]"))?;
        let v = convert(&d).map_err(|e| {
            let msg = e.value(items.py()).to_string();
            if e.is_instance_of::<pyo3::exceptions::PyValueError>(items.py()) {
                value_error(format!("{what}[{i}]: {msg}"))
            } else {
                e
            }
        })?;
        seen.push((ptr, out.len()));
        out.push(v);
    }
    Ok(out)
}

fn rows_out<'py>(
    py: Python<'py>,
    out: Option<Bound<'py, PyArray2<f64>>>,
    n: usize,
    width: usize,
    name: &str,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    match out {
        Some(a) => {
            if a.shape() != [n, width] || !a.is_c_contiguous() {
                return Err(value_error(format!(
                    "{name} must be a C-contiguous float64 array of shape ({n}, {width})"
                )));
            }
            Ok(a)
        }
        None => Ok(Array2::<f64>::zeros((n, width)).into_pyarray(py)),
    }
}

/// N full plants advanced together (see ``fmwr.BatchPlant``).
#[pyclass(module = "fmwr._fmwr", name = "BatchPlant")]
pub struct BatchPlantPy {
    batch: BatchPlant,
}

#[pymethods]
impl BatchPlantPy {
    /// Plants of ``scenarios[i]`` (dicts) seeded by ``seeds[i]``, on ``threads`` threads
    /// (None: one per core).
    #[new]
    #[pyo3(signature = (scenarios, seeds, threads = None))]
    fn new(
        scenarios: &Bound<'_, PyList>,
        seeds: Vec<u64>,
        threads: Option<usize>,
    ) -> PyResult<Self> {
        if scenarios.len() != seeds.len() {
            return Err(value_error(format!(
                "seeds must have one seed per scenario ({} scenarios, {} seeds)",
                scenarios.len(),
                seeds.len()
            )));
        }
        let owned: Vec<OwnedScenario> = convert_each(scenarios, "scenarios", scenario_of)?;
        let plants = owned
            .into_iter()
            .zip(seeds)
            .enumerate()
            .map(|(i, (s, seed))| {
                OwnedPlant::new(s, seed).map_err(|e| value_error(format!("scenarios[{i}]: {e}")))
            })
            .collect::<PyResult<Vec<_>>>()?;
        Ok(Self {
            batch: BatchPlant::new(plants, threads).map_err(to_py)?,
        })
    }

    /// Robots.
    fn __len__(&self) -> usize {
        self.batch.len()
    }

    /// Worker threads.
    #[getter]
    fn threads(&self) -> usize {
        self.batch.threads()
    }

    /// One step of every robot that has not failed (GIL released): ``tau`` ``(N, 4)``
    /// in, ``(N, 6)`` states out (written to ``out`` if given). Returns
    /// ``(states, failures)``, failures a list of ``(index, kind, message, t)`` of the
    /// robots that failed in this step (frozen until reset).
    #[pyo3(signature = (tau, out = None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        tau: PyReadonlyArray2<'py, f64>,
        out: Option<Bound<'py, PyArray2<f64>>>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Failures)> {
        let n = self.batch.len();
        let a = tau.as_array();
        if a.shape() != [n, 4] {
            return Err(value_error(format!(
                "tau must have shape ({n}, 4), one row of wheel torques (N·m) per robot (got {:?})",
                a.shape()
            )));
        }
        let tau_flat = crate::convert::row_major(&a);
        let out = rows_out(py, out, n, 6, "out")?;
        let mut buf = vec![0.0; n * 6];
        let batch = &mut self.batch;
        let failed = py
            .detach(|| batch.step(&tau_flat, &mut buf))
            .map_err(to_py)?;
        {
            let mut w = out.readwrite();
            w.as_slice_mut()
                .map_err(|_| value_error("out must be C-contiguous"))?
                .copy_from_slice(&buf);
        }
        let failures = failed
            .into_iter()
            .map(|(i, e)| {
                let (kind, t) = match e {
                    Error::Diverged { t, .. } => ("SimulationDiverged", t),
                    _ => ("ValueError", f64::NAN),
                };
                (i, kind, e.to_string(), t)
            })
            .collect();
        Ok((out, failures))
    }

    /// ``steps`` steps of every robot in one call (GIL released): ``tau``
    /// ``(steps, N, 4)`` in, ``(steps + 1, N, 6)`` states out, the first row the states
    /// before. A robot that fails keeps its last state from then on (frozen until reset).
    /// Returns ``(states, failures)``, failures as :meth:`step`'s, each with the step index
    /// it failed at: ``(index, kind, message, t, step)``.
    fn rollout<'py>(
        &mut self,
        py: Python<'py>,
        tau: PyReadonlyArray3<'py, f64>,
    ) -> PyResult<(Bound<'py, PyArray3<f64>>, RolloutFailures)> {
        let n = self.batch.len();
        let a = tau.as_array();
        let steps = a.shape()[0];
        if a.shape()[1..] != [n, 4] {
            return Err(value_error(format!(
                "tau must have shape (steps, {n}, 4), one row of wheel commands per step and robot (got {:?})",
                a.shape()
            )));
        }
        let tau_flat = crate::convert::row_major(&a);
        let mut buf = vec![0.0; (steps + 1) * n * 6];
        let batch = &mut self.batch;
        let failed = py
            .detach(|| -> Result<Vec<(usize, Error, usize)>, Error> {
                let (first, rest) = buf.split_at_mut(n * 6);
                batch.states(first)?;
                let mut failed = Vec::new();
                for (k, (row, x)) in tau_flat
                    .chunks_exact(n * 4)
                    .zip(rest.chunks_exact_mut(n * 6))
                    .enumerate()
                {
                    for (i, e) in batch.step(row, x)? {
                        failed.push((i, e, k));
                    }
                }
                Ok(failed)
            })
            .map_err(to_py)?;
        let failures = failed
            .into_iter()
            .map(|(i, e, k)| {
                let (kind, t) = match e {
                    Error::Diverged { t, .. } => ("SimulationDiverged", t),
                    _ => ("ValueError", f64::NAN),
                };
                (i, kind, e.to_string(), t, k)
            })
            .collect();
        let states = Array3::from_shape_vec((steps + 1, n, 6), buf)
            .map(|a| a.into_pyarray(py))
            .map_err(|e| value_error(e.to_string()))?;
        Ok((states, failures))
    }

    /// The ``(N, 6)`` states.
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.batch.len();
        let mut buf = vec![0.0; n * 6];
        self.batch.states(&mut buf).map_err(to_py)?;
        Array2::from_shape_vec((n, 6), buf)
            .map(|a| a.into_pyarray(py))
            .map_err(|e| value_error(e.to_string()))
    }

    /// ``(N,)`` times (s).
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let t: Vec<f64> = (0..self.batch.len())
            .map(|i| self.batch.plant(i).map_or(f64::NAN, OwnedPlant::t))
            .collect();
        t.into_pyarray(py)
    }

    /// ``(N,)`` True where a robot is frozen by a failed step.
    fn failed<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        let f: Vec<bool> = (0..self.batch.len())
            .map(|i| self.batch.failure(i).is_some())
            .collect();
        f.into_pyarray(py)
    }

    /// Robot ``i`` back to ``t = 0``, seeded by ``seed``.
    fn reset(&mut self, i: usize, seed: u64) -> PyResult<()> {
        if i >= self.batch.len() {
            return Err(value_error(format!(
                "index must be a robot index in [0, {}) (got {i})",
                self.batch.len()
            )));
        }
        self.batch.reset(i, seed).map_err(to_py)
    }

    /// What robot ``i``'s last step saw at its start (see ``SteppedPlant.last_detail``).
    fn last_detail<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Option<Bound<'py, PyDict>>> {
        let p = self.batch.plant(i).ok_or_else(|| {
            value_error(format!(
                "index must be a robot index in [0, {}) (got {i})",
                self.batch.len()
            ))
        })?;
        p.last_detail().map(|d| detail_dict(py, &d)).transpose()
    }
}

/// N controllers stepped together (see ``fmwr.BatchController``).
#[pyclass(module = "fmwr._fmwr", name = "BatchController")]
pub struct BatchControllerPy {
    batch: BatchController,
}

#[pymethods]
impl BatchControllerPy {
    /// Controllers ``controllers[i]`` for ``references[i]`` and ``params[i]`` (dicts),
    /// step ``dt``, extrapolation points seeded by ``seeds[i]``.
    #[new]
    #[pyo3(signature = (controllers, references, params, dt, seeds, threads = None))]
    fn new(
        controllers: &Bound<'_, PyList>,
        references: &Bound<'_, PyList>,
        params: &Bound<'_, PyList>,
        dt: f64,
        seeds: Vec<u64>,
        threads: Option<usize>,
    ) -> PyResult<Self> {
        let n = controllers.len();
        if references.len() != n || params.len() != n || seeds.len() != n {
            return Err(value_error(format!(
                "controllers, references, params and seeds must have one entry per robot \
                 (got {n}, {}, {}, {})",
                references.len(),
                params.len(),
                seeds.len()
            )));
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(value_error(format!(
                "dt must be finite and > 0 s (got {dt})"
            )));
        }
        let specs = convert_each(controllers, "controllers", |d| controller_of(d, 0))?;
        let refs = convert_each(references, "references", reference_of)?;
        let ps = convert_each(params, "params", params_of)?;
        let mut ctrls = Vec::with_capacity(n);
        for i in 0..n {
            let spec = specs[i].seeded(seeds[i]);
            let (r, tr) = &refs[i];
            if let Some(tr) = tr {
                tr.view()
                    .check_torque_limit(&ps[i], spec.torque_limit)
                    .map_err(|e| value_error(format!("references[{i}]: {e}")))?;
            }
            let c = spec.build(*r, &ps[i], dt).map_err(to_py)?;
            ctrls.push(OwnedController::from_parts(c, tr.clone()));
        }
        Ok(Self {
            batch: BatchController::new(ctrls, threads).map_err(to_py)?,
        })
    }

    /// Robots.
    fn __len__(&self) -> usize {
        self.batch.len()
    }

    /// One step of every controller (GIL released): times ``t`` (a float or ``(N,)``,
    /// s) and states ``x`` ``(N, 6)`` in, ``(N, 4)`` torques out (into ``out`` if given).
    #[pyo3(signature = (t, x, out = None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        x: PyReadonlyArray2<'py, f64>,
        out: Option<Bound<'py, PyArray2<f64>>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.batch.len();
        // A sequence is N times, whatever its length: NumPy < 2.3 would also read a
        // one-element array as a float (its deprecated `__float__`).
        let ts: Vec<f64> = match (t.len(), t.extract::<f64>()) {
            (Err(_), Ok(v)) => vec![v; n],
            _ => crate::convert::floats(t, "t")?,
        };
        if ts.len() != n || ts.iter().any(|v| !v.is_finite()) {
            return Err(value_error(format!(
                "t must be a finite time or {n} finite times (s)"
            )));
        }
        let a = x.as_array();
        if a.shape() != [n, 6] {
            return Err(value_error(format!(
                "x must have shape ({n}, 6), one state per robot (got {:?})",
                a.shape()
            )));
        }
        let xs = crate::convert::row_major(&a);
        if xs.iter().any(|v| !v.is_finite()) {
            return Err(value_error("x must be finite (got NaN or inf)"));
        }
        let out = rows_out(py, out, n, 4, "out")?;
        let mut buf = vec![0.0; n * 4];
        let batch = &mut self.batch;
        py.detach(|| batch.step(&ts, &xs, &mut buf))
            .map_err(to_py)?;
        {
            let mut w = out.readwrite();
            w.as_slice_mut()
                .map_err(|_| value_error("out must be C-contiguous"))?
                .copy_from_slice(&buf);
        }
        Ok(out)
    }

    /// Controller ``i`` back to its initial state.
    fn reset(&mut self, i: usize) -> PyResult<()> {
        if i >= self.batch.len() {
            return Err(value_error(format!(
                "index must be a robot index in [0, {}) (got {i})",
                self.batch.len()
            )));
        }
        self.batch.reset(i).map_err(to_py)
    }
}

/// A reference dict evaluated at times ``t``: ``(N, 9)`` rows ``q (3), q̇ (3), q̈ (3)``.
#[pyfunction]
pub fn eval_reference<'py>(
    py: Python<'py>,
    reference: &Bound<'py, PyDict>,
    t: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (r, tr) = reference_of(reference)?;
    let times = t.as_array();
    let mut out = Vec::with_capacity(times.len() * 9);
    for &ti in times.iter() {
        let s = match &tr {
            Some(tr) => tr.view().eval(ti),
            None => r.eval(ti),
        };
        out.extend_from_slice(s.q.as_slice());
        out.extend_from_slice(s.qd.as_slice());
        out.extend_from_slice(s.qdd.as_slice());
    }
    Array2::from_shape_vec((times.len(), 9), out)
        .map(|a| a.into_pyarray(py))
        .map_err(|e| value_error(e.to_string()))
}

/// What a sampled reference asks of the nominal robot of ``params``: a dict with
/// ``wheel_torque`` (N·m, the peak feed-forward), ``t`` (s, where) and ``speed`` (m/s).
#[pyfunction]
pub fn reference_demand<'py>(
    py: Python<'py>,
    reference: &Bound<'py, PyDict>,
    params: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyDict>> {
    let (_, tr) = reference_of(reference)?;
    let tr =
        tr.ok_or_else(|| value_error("reference must be a sampled reference (kind 'trajectory')"))?;
    let p = params_of(params)?;
    let d = tr.view().demand(&p);
    let out = PyDict::new(py);
    out.set_item("wheel_torque", d.wheel_torque)?;
    out.set_item("t", d.t)?;
    out.set_item("speed", d.speed)?;
    Ok(out)
}

/// Wheel speeds ``θ̇ = Bᵀ q̇`` (rad/s, fmwr's order and signs) of states ``x`` ``(N, 6)``
/// for robot parameters ``params``: ``(N, 4)``.
#[pyfunction]
pub fn wheel_speeds<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyDict>,
    x: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let p = params_of(params)?;
    let a = x.as_array();
    if a.ncols() != 6 {
        return Err(value_error(format!(
            "x must have shape (N, 6) (got {:?})",
            a.shape()
        )));
    }
    let mut out = Vec::with_capacity(a.nrows() * 4);
    for row in a.rows() {
        let xi = State::from_iterator(row.iter().copied());
        out.extend_from_slice(fmwr_core::conventions::wheel_speeds_of(&p, &xi).as_slice());
    }
    Array2::from_shape_vec((a.nrows(), 4), out)
        .map(|a| a.into_pyarray(py))
        .map_err(|e| value_error(e.to_string()))
}

/// Inertial velocities ``(ẋ, ẏ, φ̇)`` ``(N, 3)`` of wheel speeds ``w`` ``(N, 4)`` (rad/s,
/// fmwr's order and signs) at headings ``phi`` ``(N,)``: wheel odometry.
#[pyfunction]
pub fn velocity_of_wheel_speeds<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyDict>,
    phi: PyReadonlyArray1<'py, f64>,
    w: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let p = params_of(params)?;
    let (phi, w) = (phi.as_array(), w.as_array());
    if w.ncols() != 4 || w.nrows() != phi.len() {
        return Err(value_error(format!(
            "w must have shape (N, 4) and phi (N,) (got {:?} and {:?})",
            w.shape(),
            phi.shape()
        )));
    }
    let mut out = Vec::with_capacity(phi.len() * 3);
    for (row, &h) in w.rows().into_iter().zip(phi.iter()) {
        let wi = Wheels::from_iterator(row.iter().copied());
        out.extend_from_slice(
            fmwr_core::conventions::velocity_of_wheel_speeds(&p, h, &wi).as_slice(),
        );
    }
    Array2::from_shape_vec((phi.len(), 3), out)
        .map(|a| a.into_pyarray(py))
        .map_err(|e| value_error(e.to_string()))
}

/// Everything of this module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<SteppedController>()?;
    m.add_class::<StepBreakdown>()?;
    m.add_class::<SteppedPlant>()?;
    m.add_class::<BatchPlantPy>()?;
    m.add_class::<BatchControllerPy>()?;
    m.add_function(wrap_pyfunction!(eval_reference, m)?)?;
    m.add_function(wrap_pyfunction!(reference_demand, m)?)?;
    m.add_function(wrap_pyfunction!(wheel_speeds, m)?)?;
    m.add_function(wrap_pyfunction!(velocity_of_wheel_speeds, m)?)?;
    Ok(())
}
