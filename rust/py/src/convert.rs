//! Python dicts (built by `fmwr`'s dataclasses) → core structs. Every missing
//! or mistyped field raises a `ValueError` naming it; ranges are checked by
//! the core's `validate`.

use crate::errors::{to_py, value_error};
use fmwr_core::basis::Weights;
use fmwr_core::controller::{AcGains, ControllerSpec, CriticStep, InitialWeights, Kind};
use fmwr_core::profile::{Signal, Sine};
use fmwr_core::reference::{Heading, Reference};
use fmwr_core::sim::Scenario;
use fmwr_core::wheel_ground::WheelGround;
use fmwr_core::{InertiaModel, PlantConfig, RobotParams, State, Vec3, Wheels};
use numpy::PyReadonlyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

type Dict<'py> = Bound<'py, PyDict>;

pub fn item<'py>(d: &Dict<'py>, key: &str, ctx: &str) -> PyResult<Bound<'py, PyAny>> {
    d.get_item(key)?
        .ok_or_else(|| value_error(format!("{ctx} is missing the field '{key}'")))
}

pub fn f64_of(d: &Dict<'_>, key: &str, ctx: &str) -> PyResult<f64> {
    item(d, key, ctx)?
        .extract::<f64>()
        .map_err(|_| value_error(format!("{key} must be a real number")))
}

pub fn bool_of(d: &Dict<'_>, key: &str, ctx: &str) -> PyResult<bool> {
    item(d, key, ctx)?
        .extract::<bool>()
        .map_err(|_| value_error(format!("{key} must be True or False")))
}

/// A float list of length `n`; a scalar is broadcast when `broadcast`.
pub fn vec_of(v: &Bound<'_, PyAny>, key: &str, n: usize, broadcast: bool) -> PyResult<Vec<f64>> {
    if broadcast {
        if let Ok(x) = v.extract::<f64>() {
            return Ok(vec![x; n]);
        }
    }
    let out: Vec<f64> = if let Ok(a) = v.extract::<PyReadonlyArray1<'_, f64>>() {
        a.as_slice()
            .map_err(|_| value_error(format!("{key} must be contiguous")))?
            .to_vec()
    } else {
        v.extract::<Vec<f64>>()
            .map_err(|_| value_error(format!("{key} must be a sequence of {n} real numbers")))?
    };
    if out.len() != n {
        return Err(value_error(format!(
            "{key} must have {n} entries (got {})",
            out.len()
        )));
    }
    Ok(out)
}

pub fn params_of(d: &Dict<'_>) -> PyResult<RobotParams> {
    let ctx = "RobotParams";
    let m33: String = item(d, "m33", ctx)?
        .extract()
        .map_err(|_| value_error("m33 must be 'exact' or 'paper'"))?;
    let m33 = match m33.as_str() {
        "exact" => InertiaModel::Exact,
        "paper" => InertiaModel::Paper,
        _ => {
            return Err(value_error(format!(
                "m33 must be 'exact' or 'paper' (got '{m33}')"
            )))
        }
    };
    let p = RobotParams {
        mb: f64_of(d, "mb", ctx)?,
        mw: f64_of(d, "mw", ctx)?,
        a: f64_of(d, "a", ctx)?,
        b: f64_of(d, "b", ctx)?,
        r: f64_of(d, "r", ctx)?,
        Ib: f64_of(d, "Ib", ctx)?,
        Iw: f64_of(d, "Iw", ctx)?,
        g: f64_of(d, "g", ctx)?,
        m33,
    };
    p.validate().map_err(to_py)?;
    Ok(p)
}

pub fn wheel_ground_of(d: &Dict<'_>) -> PyResult<WheelGround> {
    let ctx = "wheel_ground";
    let wg = WheelGround {
        slip: bool_of(d, "slip", ctx)?,
        rho_max: f64_of(d, "rho_max", ctx)?,
        mu_roll: f64_of(d, "mu_roll", ctx)?,
        omega_s: f64_of(d, "omega_s", ctx)?,
        b_visc: f64_of(d, "b_visc", ctx)?,
    };
    wg.validate().map_err(to_py)?;
    Ok(wg)
}

/// A signal that owns its samples.
pub enum OwnedSignal {
    Sines(Signal<'static>),
    Samples(Vec<f64>, Vec<f64>),
}

impl OwnedSignal {
    pub fn as_signal(&self) -> Signal<'_> {
        match self {
            OwnedSignal::Sines(s) => *s,
            // validated when built
            OwnedSignal::Samples(t, v) => Signal::Samples { t, v },
        }
    }
}

pub fn signal_of(v: &Bound<'_, PyAny>, name: &'static str) -> PyResult<OwnedSignal> {
    let d = v
        .cast::<PyDict>()
        .map_err(|_| value_error(format!("{name} must be a profile")))?;
    let kind: String = item(d, "kind", name)?
        .extract()
        .map_err(|_| value_error(format!("{name}.kind must be 'sines' or 'samples'")))?;
    match kind.as_str() {
        "sines" => {
            let offset = f64_of(d, "offset", name)?;
            let terms_any = item(d, "terms", name)?;
            let raw: Vec<Vec<f64>> = terms_any.extract().map_err(|_| {
                value_error(format!(
                    "{name}.terms must be a list of (amplitude, omega, phase)"
                ))
            })?;
            let mut terms = Vec::with_capacity(raw.len());
            for t in raw {
                if t.len() != 3 {
                    return Err(value_error(format!(
                        "{name}.terms entries must be (amplitude, omega, phase)"
                    )));
                }
                terms.push(Sine {
                    amp: t[0],
                    omega: t[1],
                    phase: t[2],
                });
            }
            Ok(OwnedSignal::Sines(
                Signal::sines(name, offset, &terms).map_err(to_py)?,
            ))
        }
        "samples" => {
            let t: Vec<f64> = item(d, "t", name)?
                .extract()
                .map_err(|_| value_error(format!("{name}.t must be a 1-D float array")))?;
            let vals: Vec<f64> = item(d, "v", name)?
                .extract()
                .map_err(|_| value_error(format!("{name}.v must be a 1-D float array")))?;
            Signal::samples(name, &t, &vals).map_err(to_py)?;
            Ok(OwnedSignal::Samples(t, vals))
        }
        _ => Err(value_error(format!(
            "{name}.kind must be 'sines' or 'samples' (got '{kind}')"
        ))),
    }
}

pub fn reference_of(d: &Dict<'_>) -> PyResult<Reference> {
    let ctx = "reference";
    let kind: String = item(d, "kind", ctx)?
        .extract()
        .map_err(|_| value_error("reference.kind must be 'circle' or 'figure_eight'"))?;
    let center = vec_of(&item(d, "center", ctx)?, "reference.center", 2, false)?;
    let h = item(d, "heading", ctx)?;
    let heading =
        if h.is_none() {
            Heading::Tangent
        } else if let Ok(s) = h.extract::<String>() {
            if s == "tangent" {
                Heading::Tangent
            } else {
                return Err(value_error(format!(
                    "reference.heading must be 'tangent' or an angle in rad (got '{s}')"
                )));
            }
        } else {
            Heading::Fixed(h.extract().map_err(|_| {
                value_error("reference.heading must be 'tangent' or an angle in rad")
            })?)
        };
    let r = match kind.as_str() {
        "circle" => Reference::Circle {
            radius: f64_of(d, "radius", ctx)?,
            omega: f64_of(d, "omega", ctx)?,
            center: [center[0], center[1]],
            phase: f64_of(d, "phase", ctx)?,
            heading,
        },
        "figure_eight" => Reference::FigureEight {
            amplitude: f64_of(d, "amplitude", ctx)?,
            omega: f64_of(d, "omega", ctx)?,
            center: [center[0], center[1]],
            heading,
        },
        _ => {
            return Err(value_error(format!(
                "reference.kind must be 'circle' or 'figure_eight' (got '{kind}')"
            )))
        }
    };
    r.validate().map_err(to_py)?;
    Ok(r)
}

/// The owned parts of a scenario; `scenario()` borrows them.
pub struct OwnedScenario {
    pub plant: PlantConfig,
    pub reference: Reference,
    pub x0: State,
    pub com: [OwnedSignal; 2],
    pub mass: OwnedSignal,
    pub slip: OwnedSignal,
    pub noise_std: f64,
    pub tau_ext: Wheels,
    pub duration: f64,
    pub dt: f64,
}

impl OwnedScenario {
    pub fn scenario(&self, seed: u64) -> Scenario<'_> {
        Scenario {
            plant: self.plant,
            reference: self.reference,
            x0: self.x0,
            com: [self.com[0].as_signal(), self.com[1].as_signal()],
            mass: self.mass.as_signal(),
            slip: self.slip.as_signal(),
            noise_std: self.noise_std,
            tau_ext: self.tau_ext,
            duration: self.duration,
            dt: self.dt,
            seed,
        }
    }
}

pub fn scenario_of(d: &Dict<'_>) -> PyResult<OwnedScenario> {
    let ctx = "Scenario";
    let params = params_of(item(d, "params", ctx)?.cast::<PyDict>()?)?;
    let wheel_ground = wheel_ground_of(item(d, "wheel_ground", ctx)?.cast::<PyDict>()?)?;
    let plant = PlantConfig {
        params,
        wheel_ground,
        com_dynamics: bool_of(d, "com_dynamics", ctx)?,
    };
    let x0 = State::from_vec(vec_of(&item(d, "x0", ctx)?, "x0", 6, false)?);
    let s = OwnedScenario {
        plant,
        reference: reference_of(item(d, "reference", ctx)?.cast::<PyDict>()?)?,
        x0,
        com: [
            signal_of(&item(d, "com_x", ctx)?, "com_x")?,
            signal_of(&item(d, "com_y", ctx)?, "com_y")?,
        ],
        mass: signal_of(&item(d, "mass", ctx)?, "mass")?,
        slip: signal_of(&item(d, "slip", ctx)?, "slip")?,
        noise_std: f64_of(d, "noise_std", ctx)?,
        tau_ext: Wheels::from_vec(vec_of(&item(d, "tau_ext", ctx)?, "tau_ext", 4, true)?),
        duration: f64_of(d, "duration", ctx)?,
        dt: f64_of(d, "dt", ctx)?,
    };
    s.scenario(0).validate().map_err(to_py)?;
    Ok(s)
}

/// Gain names a controller accepts.
pub const AC_KEYS: &[&str] = &[
    "R",
    "Q",
    "gamma",
    "eta_c",
    "eta_a1",
    "eta_a2",
    "eta_a",
    "beta",
    "nu",
    "k_M",
    "Gamma0",
    "Gamma_max",
    "cross_term",
    "critic_step",
    "w0",
];
pub const RISE_KEYS: &[&str] = &["lambda1", "lambda2", "beta1", "ks"];
pub const PD_KEYS: &[&str] = &["Kp", "Kd"];
pub const LEARN_KEYS: &[&str] = &[
    "learning",
    "n_points",
    "box_pos",
    "box_vel",
    "around_current",
    "eta_c1",
    "eta_c2",
    "forgetting",
    "prior",
    "nu_ls",
    "guard",
    "guard_margin",
    "escape_tol",
];
pub const COMMON_KEYS: &[&str] = &["torque_limit"];

/// The gains `kind` accepts.
pub fn valid_keys(kind: Kind) -> Vec<&'static str> {
    let mut v: Vec<&'static str> = COMMON_KEYS.to_vec();
    match kind {
        Kind::ComputedTorque => v.extend_from_slice(PD_KEYS),
        Kind::RiseOnly => {
            v.extend_from_slice(RISE_KEYS);
            v.extend_from_slice(&["R", "Q", "gamma", "k_M"]);
        }
        Kind::RiseLqr | Kind::Lqr => {
            v.extend_from_slice(&["R", "Q", "gamma", "k_M"]);
            if kind.has_rise() {
                v.extend_from_slice(RISE_KEYS);
            }
        }
        _ => {
            v.extend_from_slice(AC_KEYS);
            v.extend_from_slice(LEARN_KEYS);
            if kind.has_rise() {
                v.extend_from_slice(RISE_KEYS);
            }
        }
    }
    v
}

fn get<'py>(d: &Dict<'py>, key: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
    d.get_item(key)
}

fn f(v: &Bound<'_, PyAny>, key: &str) -> PyResult<f64> {
    v.extract::<f64>()
        .map_err(|_| value_error(format!("{key} must be a real number")))
}

/// Controller dict `{name, **gains}` → spec; `seed` seeds the extrapolation points.
pub fn controller_of(d: &Dict<'_>, seed: u64) -> PyResult<ControllerSpec> {
    let name: String = item(d, "name", "controller")?
        .extract()
        .map_err(|_| value_error("controller must be a controller name (a string)"))?;
    let kind = Kind::from_name(&name).ok_or_else(|| {
        let names: Vec<&str> = Kind::ALL.iter().map(|k| k.name()).collect();
        value_error(format!(
            "controller must be one of {} (got '{name}')",
            names.join(", ")
        ))
    })?;
    let valid = valid_keys(kind);
    for (k, _) in d.iter() {
        let k: String = k
            .extract()
            .map_err(|_| value_error("gain names must be strings"))?;
        if k != "name" && !valid.contains(&k.as_str()) {
            return Err(value_error(format!(
                "unknown gain '{k}' for controller {name}; valid: {}",
                valid.join(", ")
            )));
        }
    }
    // learning mode first: it changes the defaults of the other gains
    let learning = match get(d, "learning")? {
        Some(v) => v
            .extract::<String>()
            .map_err(|_| value_error("learning must be 'paper' or 'extrapolated'"))?,
        None => "paper".into(),
    };
    let mut spec = match learning.as_str() {
        "paper" => ControllerSpec::new(kind),
        "extrapolated" if matches!(kind, Kind::RiseAc | Kind::RobustRl | Kind::AcOnly) => ControllerSpec::extrapolated(kind),
        "extrapolated" => {
            return Err(value_error(format!(
                "learning='extrapolated' needs an actor-critic controller (rise_ac, robust_rl, ac_only), not {name}"
            )))
        }
        _ => return Err(value_error(format!("learning must be 'paper' or 'extrapolated' (got '{learning}')"))),
    };
    if let Some(x) = spec.extrapolation.as_mut() {
        x.seed = fmwr_core::rng::derive_seed(seed, 2);
    }
    let ac: &mut AcGains = &mut spec.ac;
    macro_rules! set_f {
        ($target:expr, $key:literal) => {
            if let Some(v) = get(d, $key)? {
                $target = f(&v, $key)?;
            }
        };
    }
    macro_rules! set_b {
        ($target:expr, $key:literal) => {
            if let Some(v) = get(d, $key)? {
                $target = v
                    .extract()
                    .map_err(|_| value_error(concat!($key, " must be True or False")))?;
            }
        };
    }
    set_f!(ac.R, "R");
    if let Some(v) = get(d, "Q")? {
        let q = vec_of(&v, "Q", 6, true)?;
        ac.Q.copy_from_slice(&q);
    }
    set_f!(ac.gamma, "gamma");
    set_f!(ac.eta_c, "eta_c");
    set_f!(ac.eta_a1, "eta_a1");
    set_f!(ac.eta_a2, "eta_a2");
    set_f!(ac.eta_a, "eta_a");
    set_f!(ac.beta, "beta");
    set_f!(ac.nu, "nu");
    set_f!(ac.k_M, "k_M");
    set_f!(ac.Gamma0, "Gamma0");
    set_f!(ac.Gamma_max, "Gamma_max");
    set_b!(ac.cross_term, "cross_term");
    if let Some(v) = get(d, "critic_step")? {
        let s: String = v
            .extract()
            .map_err(|_| value_error("critic_step must be 'semi_implicit' or 'euler'"))?;
        ac.critic_step = match s.as_str() {
            "semi_implicit" => CriticStep::SemiImplicit,
            "euler" => CriticStep::ExplicitEuler,
            _ => {
                return Err(value_error(format!(
                    "critic_step must be 'semi_implicit' or 'euler' (got '{s}')"
                )))
            }
        };
    }
    ac.validate().map_err(to_py)?;
    if let Some(mut x) = spec.extrapolation {
        if let Some(v) = get(d, "n_points")? {
            if v.is_instance_of::<pyo3::types::PyBool>() {
                return Err(value_error(
                    "n_points must be an integer in [0, 10000] (got a bool)",
                ));
            }
            let n: i64 = v
                .extract()
                .map_err(|_| value_error("n_points must be an integer in [0, 10000]"))?;
            if !(0..=10_000).contains(&n) {
                return Err(value_error(format!(
                    "n_points must be an integer in [0, 10000] (got {n})"
                )));
            }
            x.n_points = n as usize;
        }
        set_f!(x.box_pos, "box_pos");
        set_f!(x.box_vel, "box_vel");
        set_f!(x.eta_c1, "eta_c1");
        set_f!(x.eta_c2, "eta_c2");
        set_f!(x.forgetting, "forgetting");
        set_f!(x.prior, "prior");
        set_f!(x.nu, "nu_ls");
        set_f!(x.guard_margin, "guard_margin");
        set_f!(x.escape_tol, "escape_tol");
        set_b!(x.around_current, "around_current");
        set_b!(x.guard, "guard");
        x.validate().map_err(to_py)?;
        spec.extrapolation = Some(x);
    } else {
        for key in &LEARN_KEYS[1..] {
            if get(d, key)?.is_some() {
                return Err(value_error(format!(
                    "{key} applies to learning='extrapolated' only"
                )));
            }
        }
    }
    if let Some(v) = get(d, "w0")? {
        spec.w0 = if let Ok(s) = v.extract::<String>() {
            match s.as_str() {
                "ideal" => InitialWeights::Ideal,
                "zero" => InitialWeights::Zero,
                _ => {
                    return Err(value_error(format!(
                        "w0 must be 'ideal', 'zero' or a pair (Wc, Wa) of 21 weights (got '{s}')"
                    )))
                }
            }
        } else {
            let pair = v
                .cast::<PyTuple>()
                .map(|t| t.as_any().clone())
                .or_else(|_| v.cast::<PyList>().map(|l| l.as_any().clone()));
            let pair = pair.map_err(|_| {
                value_error("w0 must be 'ideal', 'zero' or a pair (Wc, Wa) of 21 weights")
            })?;
            let wc = vec_of(&pair.get_item(0)?, "w0[0] (Wc)", 21, false)?;
            let wa = vec_of(&pair.get_item(1)?, "w0[1] (Wa)", 21, false)?;
            InitialWeights::Given(Weights::from_vec(wc), Weights::from_vec(wa))
        };
    }
    let r = &mut spec.rise;
    if let Some(v) = get(d, "lambda1")? {
        r.lambda1 = Vec3::from_vec(vec_of(&v, "lambda1", 3, true)?);
    }
    set_f!(r.lambda2, "lambda2");
    set_f!(r.beta1, "beta1");
    set_f!(r.ks, "ks");
    r.validate().map_err(to_py)?;
    if let Some(v) = get(d, "Kp")? {
        spec.pd.Kp = Vec3::from_vec(vec_of(&v, "Kp", 3, true)?);
    }
    if let Some(v) = get(d, "Kd")? {
        spec.pd.Kd = Vec3::from_vec(vec_of(&v, "Kd", 3, true)?);
    }
    if let Some(v) = get(d, "torque_limit")? {
        if !v.is_none() {
            spec.torque_limit = f(&v, "torque_limit")?;
            if spec.torque_limit.is_nan() || spec.torque_limit <= 0.0 {
                return Err(value_error(format!(
                    "torque_limit must be > 0 N·m or None (got {})",
                    spec.torque_limit
                )));
            }
        }
    }
    Ok(spec)
}
