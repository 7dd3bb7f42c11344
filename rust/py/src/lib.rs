//! pyo3 bindings of fmwr-core: conversion, errors, GIL release. No algorithm here.
#![deny(elided_lifetimes_in_paths)]
#![allow(non_snake_case)]

mod convert;
mod errors;
mod sweep;

use convert::{controller_of, params_of, scenario_of, valid_keys};
use errors::{to_py, value_error, SimulationDiverged};
use fmwr_core::controller::Kind;
use fmwr_core::sim::{run, Recording};
use fmwr_core::{Exo, Plant, PlantConfig, State, Wheels};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn state_of(x0: &PyReadonlyArray1<'_, f64>) -> PyResult<State> {
    let s = x0
        .as_slice()
        .map_err(|_| value_error("x0 must be a contiguous float array"))?;
    if s.len() != 6 {
        return Err(value_error(format!(
            "x0 must have shape (6,) = [x, y, phi, xdot, ydot, phidot] (got {} entries)",
            s.len()
        )));
    }
    if s.iter().any(|v| !v.is_finite()) {
        return Err(value_error("x0 must be finite (got NaN or inf)"));
    }
    Ok(State::from_column_slice(s))
}

fn torques_of(tau: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<Wheels>> {
    let a = tau.as_array();
    if a.ncols() != 4 || a.nrows() == 0 {
        return Err(value_error(format!(
            "tau must have shape (N, 4) with N >= 1 (got {:?})",
            a.shape()
        )));
    }
    if a.iter().any(|v| !v.is_finite()) {
        return Err(value_error("tau must be finite (got NaN or inf)"));
    }
    Ok(a.rows()
        .into_iter()
        .map(|r| Wheels::new(r[0], r[1], r[2], r[3]))
        .collect())
}

fn check_dt(dt: f64) -> PyResult<()> {
    if dt.is_finite() && dt > 0.0 {
        Ok(())
    } else {
        Err(value_error(format!(
            "dt must be finite and > 0 s (got {dt})"
        )))
    }
}

fn rows<'py>(py: Python<'py>, v: Vec<f64>, width: usize) -> PyResult<Bound<'py, PyAny>> {
    let n = v.len().checked_div(width).unwrap_or(0);
    let a = Array2::from_shape_vec((n, width), v).map_err(|e| value_error(e.to_string()))?;
    Ok(a.into_pyarray(py).into_any())
}

/// Ideal plant (D = 0, constant COM) rolled out by RK4. Returns `(N + 1, 6)`.
#[pyfunction]
#[pyo3(signature = (params, x0, tau, dt, com))]
fn rollout<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyDict>,
    x0: PyReadonlyArray1<'py, f64>,
    tau: PyReadonlyArray2<'py, f64>,
    dt: f64,
    com: (f64, f64),
) -> PyResult<Bound<'py, PyAny>> {
    let p = params_of(params)?;
    let x0 = state_of(&x0)?;
    let taus = torques_of(&tau)?;
    check_dt(dt)?;
    let plant = Plant::new(PlantConfig::ideal(p)).map_err(to_py)?;
    let exo = Exo::fixed_com(com.0, com.1, p.mb);
    plant.check_exo(0.0, &exo).map_err(to_py)?;
    let out = py.detach(move || -> Result<Vec<f64>, fmwr_core::Error> {
        let mut out = Vec::with_capacity((taus.len() + 1) * 6);
        let mut x = x0;
        out.extend_from_slice(x.as_slice());
        let zero = Wheels::zeros();
        for (k, t) in taus.iter().enumerate() {
            x = plant.step(&x, t, &zero, [&exo, &exo, &exo], dt);
            if !x.iter().all(|v| v.is_finite() && v.abs() < 1e6) {
                return Err(fmwr_core::Error::Diverged {
                    t: k as f64 * dt,
                    step: k,
                    quantity: "state",
                });
            }
            out.extend_from_slice(x.as_slice());
        }
        Ok(out)
    });
    rows(py, out.map_err(to_py)?, 6)
}

/// Open-loop rollout of a scenario's full plant (slip, friction, moving COM and
/// mass, noise) under given torques. Returns a dict of arrays.
#[pyfunction]
#[pyo3(signature = (scenario, tau, seed))]
fn rollout_disturbed<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyDict>,
    tau: PyReadonlyArray2<'py, f64>,
    seed: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let owned = scenario_of(scenario)?;
    let taus = torques_of(&tau)?;
    let result = py.detach(|| -> Result<[Vec<f64>; 7], fmwr_core::Error> {
        let scn = owned.scenario(seed);
        let plant = Plant::new(scn.plant)?;
        let dt = scn.dt;
        let mut rng = fmwr_core::rng::Rng::new(fmwr_core::rng::derive_seed(seed, 1));
        let n = taus.len();
        let mut xs = Vec::with_capacity((n + 1) * 6);
        let (mut loads, mut slip, mut d, mut com, mut noise_log, mut tau_eff) = (
            Vec::new(),
            Vec::new(),
            Vec::new(),
            Vec::new(),
            Vec::new(),
            Vec::new(),
        );
        let mut x = scn.x0;
        xs.extend_from_slice(x.as_slice());
        for (k, tau) in taus.iter().enumerate() {
            let t = k as f64 * dt;
            let exo0 = scn.exo(t);
            plant.check_exo(t, &exo0)?;
            let noise = if scn.noise_std > 0.0 {
                Wheels::from_fn(|_, _| rng.normal() * scn.noise_std)
            } else {
                Wheels::zeros()
            };
            let ext = noise + scn.tau_ext;
            let wd = plant.wheels(&x, tau, &ext, &exo0);
            loads.extend_from_slice(wd.loads.as_slice());
            slip.extend_from_slice(wd.slip.as_slice());
            tau_eff.extend_from_slice(wd.tau_eff.as_slice());
            d.extend_from_slice(plant.lumped_disturbance(&x, tau, &ext, &exo0).as_slice());
            com.extend_from_slice(exo0.c.as_slice());
            noise_log.extend_from_slice(noise.as_slice());
            x = plant.step(
                &x,
                tau,
                &ext,
                [&exo0, &scn.exo(t + 0.5 * dt), &scn.exo(t + dt)],
                dt,
            );
            if !x.iter().all(|v| v.is_finite() && v.abs() < 1e6) {
                return Err(fmwr_core::Error::Diverged {
                    t,
                    step: k,
                    quantity: "state",
                });
            }
            xs.extend_from_slice(x.as_slice());
        }
        Ok([xs, loads, slip, d, com, noise_log, tau_eff])
    });
    let [xs, loads, slip, d, com, noise, tau_eff] = result.map_err(to_py)?;
    let out = PyDict::new(py);
    out.set_item("x", rows(py, xs, 6)?)?;
    out.set_item("loads", rows(py, loads, 4)?)?;
    out.set_item("slip", rows(py, slip, 4)?)?;
    out.set_item("d_true", rows(py, d, 3)?)?;
    out.set_item("com", rows(py, com, 2)?)?;
    out.set_item("noise", rows(py, noise, 4)?)?;
    out.set_item("tau_eff", rows(py, tau_eff, 4)?)?;
    Ok(out)
}

fn metrics_dict<'py>(
    py: Python<'py>,
    m: &fmwr_core::metrics::Metrics,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("rmse", m.rmse.to_vec())?;
    d.set_item("rmse_steady", m.rmse_steady.to_vec())?;
    d.set_item("max_error", m.max_error.to_vec())?;
    d.set_item("max_error_steady", m.max_error_steady.to_vec())?;
    d.set_item("effort", m.effort)?;
    d.set_item("effort_l2", m.effort_l2)?;
    d.set_item("peak_torque", m.peak_torque)?;
    d.set_item("weight_settle_time", m.weight_settle_time)?;
    d.set_item("critic_error", m.critic_error)?;
    d.set_item("actor_error", m.actor_error)?;
    d.set_item("critic_below_5pct", m.critic_below_5pct)?;
    d.set_item("critic_below_1pct", m.critic_below_1pct)?;
    d.set_item("actor_below_5pct", m.actor_below_5pct)?;
    d.set_item("actor_below_1pct", m.actor_below_1pct)?;
    d.set_item("guard_rejections", m.guard_rejections)?;
    Ok(d)
}

fn recording_dict<'py>(py: Python<'py>, r: Recording, out: &Bound<'py, PyDict>) -> PyResult<()> {
    out.set_item("t", r.t.into_pyarray(py))?;
    out.set_item("x", rows(py, r.x, 6)?)?;
    out.set_item("x_ref", rows(py, r.x_ref, 6)?)?;
    out.set_item("tau", rows(py, r.tau, 4)?)?;
    out.set_item("F_ff", rows(py, r.F_ff, 3)?)?;
    out.set_item("F_rl", rows(py, r.F_rl, 3)?)?;
    out.set_item("chi", rows(py, r.chi, 3)?)?;
    out.set_item("d_true", rows(py, r.d_true, 3)?)?;
    out.set_item("loads", rows(py, r.loads, 4)?)?;
    out.set_item("slip", rows(py, r.slip, 4)?)?;
    out.set_item("com", rows(py, r.com, 2)?)?;
    out.set_item("mass", r.mass.into_pyarray(py))?;
    out.set_item("bellman", r.bellman.into_pyarray(py))?;
    out.set_item("Wc", rows(py, r.Wc, 21)?)?;
    out.set_item("Wa", rows(py, r.Wa, 21)?)?;
    out.set_item("guard", r.guard.into_pyarray(py))?;
    Ok(())
}

/// Closed-loop run in Rust with the GIL released. Returns a dict: arrays (if
/// `record`), `metrics`, `W_star`.
#[pyfunction]
#[pyo3(signature = (scenario, controller, seed, record = true))]
fn simulate<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyDict>,
    controller: &Bound<'py, PyDict>,
    seed: u64,
    record: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let owned = scenario_of(scenario)?;
    let spec = controller_of(controller, seed)?;
    let p = owned.plant.params;
    let W_star = spec.ideal_weights(&p).map_err(to_py)?;
    let mut ctrl = spec.build(owned.reference, &p, owned.dt).map_err(to_py)?;
    let res = py.detach(|| run(&owned.scenario(seed), &mut ctrl, W_star, record));
    let res = res.map_err(to_py)?;
    let out = PyDict::new(py);
    out.set_item("metrics", metrics_dict(py, &res.metrics)?)?;
    out.set_item("W_star", res.W_star.map(|w| w.as_slice().to_vec()))?;
    if let Some(r) = res.recording {
        recording_dict(py, r, &out)?;
    }
    Ok(out)
}

/// Validate robot parameters (raises `ValueError` naming the field).
#[pyfunction]
fn validate_params(params: &Bound<'_, PyDict>) -> PyResult<()> {
    params_of(params).map(|_| ())
}

/// Validate a scenario dict (raises `ValueError` naming the field).
#[pyfunction]
fn validate_scenario(scenario: &Bound<'_, PyDict>) -> PyResult<()> {
    scenario_of(scenario).map(|_| ())
}

/// Validate a controller dict (raises `ValueError` naming the gain).
#[pyfunction]
fn validate_controller(controller: &Bound<'_, PyDict>) -> PyResult<()> {
    controller_of(controller, 0).map(|_| ())
}

/// `fmwr_core::rng::derive_seed(seed, index)`: the seed of stream `index` of a family.
#[pyfunction]
fn derive_seed(seed: u64, index: u64) -> u64 {
    fmwr_core::rng::derive_seed(seed, index)
}

/// Names of the shipped controllers.
#[pyfunction]
fn controller_names() -> Vec<&'static str> {
    Kind::ALL.iter().map(|k| k.name()).collect()
}

/// Gain names a controller accepts.
#[pyfunction]
fn valid_gains(name: &str) -> PyResult<Vec<&'static str>> {
    let kind =
        Kind::from_name(name).ok_or_else(|| value_error(format!("unknown controller '{name}'")))?;
    Ok(valid_keys(kind))
}

/// The ideal weights `W*` for a controller dict and robot parameters (None without weights).
#[pyfunction]
fn ideal_weights(
    params: &Bound<'_, PyDict>,
    controller: &Bound<'_, PyDict>,
) -> PyResult<Option<Vec<f64>>> {
    let p = params_of(params)?;
    let spec = controller_of(controller, 0)?;
    Ok(spec
        .ideal_weights(&p)
        .map_err(to_py)?
        .map(|w| w.as_slice().to_vec()))
}

#[pymodule]
fn _fmwr(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(rollout, m)?)?;
    m.add_function(wrap_pyfunction!(rollout_disturbed, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(controller_names, m)?)?;
    m.add_function(wrap_pyfunction!(derive_seed, m)?)?;
    m.add_function(wrap_pyfunction!(valid_gains, m)?)?;
    m.add_function(wrap_pyfunction!(ideal_weights, m)?)?;
    m.add_function(wrap_pyfunction!(validate_params, m)?)?;
    m.add_function(wrap_pyfunction!(validate_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(validate_controller, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add(
        "SimulationDiverged",
        m.py().get_type::<SimulationDiverged>(),
    )?;
    Ok(())
}
