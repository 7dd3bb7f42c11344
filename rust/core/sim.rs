//! The closed loop (std): scenario, run, recording.
//!
//! Per step k (t = k Δt): the controller reads the measured state, its torques
//! are held over [t, t + Δt]; the Gaussian disturbance torque is drawn once per
//! step and held (spec item 8); the plant advances by one RK4 step with the COM,
//! mass and slip profiles evaluated at t, t + Δt/2, t + Δt.

use crate::basis::Weights;
use crate::controller::{Controller, StepInfo};
use crate::dynamics::{State, Vec2, Wheels};
use crate::error::{non_negative, positive, Error};
use crate::metrics::{Metrics, MetricsAccumulator};
use crate::plant::{Exo, Plant, PlantConfig};
use crate::profile::{GridSignal, Signal};
use crate::reference::Reference;
use crate::rng::{derive_seed, Rng};

/// A closed-loop scenario. Borrowed sample profiles keep it heap-free.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scenario<'a> {
    /// plant
    pub plant: PlantConfig,
    /// reference trajectory
    pub reference: Reference,
    /// initial state (eq. 54 by default)
    pub x0: State,
    /// COM x(t), y(t) in the body frame (m)
    pub com: [Signal<'a>; 2],
    /// body mass mb(t) (kg)
    pub mass: Signal<'a>,
    /// slip level ρ0(t)
    pub slip: Signal<'a>,
    /// std of the Gaussian disturbance torque per wheel (N·m)
    pub noise_std: f64,
    /// constant external disturbance torque per wheel (N·m)
    pub tau_ext: Wheels,
    /// duration (s)
    pub duration: f64,
    /// step (s)
    pub dt: f64,
    /// seed of the noise
    pub seed: u64,
}

impl<'a> Scenario<'a> {
    /// Range checks, incl. the COM at t = 0 and a sinusoidal COM whose bound exceeds the footprint.
    pub fn validate(&self) -> Result<(), Error> {
        self.plant.params.validate()?;
        self.plant.wheel_ground.validate()?;
        self.reference.validate()?;
        for v in self.x0.iter() {
            crate::error::finite("x0", *v)?;
        }
        non_negative("noise_std", self.noise_std)?;
        for v in self.tau_ext.iter() {
            crate::error::finite("tau_ext", *v)?;
        }
        positive("duration", self.duration)?;
        positive("dt", self.dt)?;
        if self.dt > self.duration {
            return Err(Error::InvalidParameter {
                name: "dt",
                value: self.dt,
                expected: "<= duration",
            });
        }
        if self.steps() > 100_000_000 {
            return Err(Error::InvalidParameter {
                name: "duration",
                value: self.duration,
                expected: "at most 1e8 steps (duration/dt)",
            });
        }
        let p = &self.plant.params;
        let (bx, by) = (self.com[0].bound(), self.com[1].bound());
        if bx >= p.a || by >= p.b {
            return Err(Error::ComProfileOutsideFootprint {
                cx_bound: bx,
                cy_bound: by,
                a: p.a,
                b: p.b,
            });
        }
        if self.mass.lower_bound() <= 0.0 {
            return Err(Error::InvalidParameter {
                name: "payload",
                value: self.mass.lower_bound(),
                expected:
                    "such that the body mass mb + payload(t) stays > 0 kg (value: its lower bound)",
            });
        }
        if self.slip.bound() >= 1.0 {
            return Err(Error::InvalidParameter {
                name: "slip",
                value: self.slip.bound(),
                expected: "a slip level with |ρ0(t)| < 1",
            });
        }
        Ok(())
    }

    /// Number of steps N = round(duration / dt).
    pub fn steps(&self) -> usize {
        let n = self.duration / self.dt;
        if n.is_finite() && n > 0.0 {
            (n + 0.5) as usize
        } else {
            0
        }
    }

    /// The exogenous inputs at time t.
    #[inline]
    pub fn exo(&self, t: f64) -> Exo {
        let cx = self.com[0].eval(t);
        let cy = self.com[1].eval(t);
        Exo {
            c: Vec2::new(cx.v, cy.v),
            cd: Vec2::new(cx.d, cy.d),
            cdd: Vec2::new(cx.dd, cy.dd),
            mb: self.mass.eval(t).v,
            rho0: self.slip.eval(t).v,
        }
    }
}

/// The scenario's profiles on the half-step grid `j Δt/2` (see [`GridSignal`]).
struct ExoGrid<'a> {
    com: [GridSignal<'a>; 2],
    mass: GridSignal<'a>,
    slip: GridSignal<'a>,
}

impl<'a> ExoGrid<'a> {
    fn new(scn: &Scenario<'a>) -> Self {
        let h = 0.5 * scn.dt;
        Self {
            com: [
                GridSignal::new(scn.com[0], h),
                GridSignal::new(scn.com[1], h),
            ],
            mass: GridSignal::new(scn.mass, h),
            slip: GridSignal::new(scn.slip, h),
        }
    }

    #[inline]
    fn next_exo(&mut self) -> Exo {
        let cx = self.com[0].next_value();
        let cy = self.com[1].next_value();
        Exo {
            c: Vec2::new(cx.v, cy.v),
            cd: Vec2::new(cx.d, cy.d),
            cdd: Vec2::new(cx.dd, cy.dd),
            mb: self.mass.next_value().v,
            rho0: self.slip.next_value().v,
        }
    }
}

/// Everything a run records at each sample, row-major `(N + 1) × width`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Recording {
    /// time (s)
    pub t: Vec<f64>,
    /// state `[x, y, φ, ẋ, ẏ, φ̇]`
    pub x: Vec<f64>,
    /// reference pose and velocity `[xr, yr, φr, ẋr, ẏr, φ̇r]`
    pub x_ref: Vec<f64>,
    /// wheel torques (N·m)
    pub tau: Vec<f64>,
    /// feed-forward generalised force
    pub F_ff: Vec<f64>,
    /// RL generalised force
    pub F_rl: Vec<f64>,
    /// RISE term χ
    pub chi: Vec<f64>,
    /// true lumped disturbance d = M0 q̈ − B τ
    pub d_true: Vec<f64>,
    /// wheel normal loads (N)
    pub loads: Vec<f64>,
    /// wheel slip ratios
    pub slip: Vec<f64>,
    /// COM (m)
    pub com: Vec<f64>,
    /// body mass (kg)
    pub mass: Vec<f64>,
    /// Bellman error
    pub bellman: Vec<f64>,
    /// critic weights (21 per sample, empty without weights)
    pub Wc: Vec<f64>,
    /// actor weights
    pub Wa: Vec<f64>,
    /// guard refusals (0/1)
    pub guard: Vec<f64>,
}

impl Recording {
    fn with_capacity(n: usize, weights: bool) -> Self {
        let v = |w: usize| Vec::with_capacity(n * w);
        Self {
            t: v(1),
            x: v(6),
            x_ref: v(6),
            tau: v(4),
            F_ff: v(3),
            F_rl: v(3),
            chi: v(3),
            d_true: v(3),
            loads: v(4),
            slip: v(4),
            com: v(2),
            mass: v(1),
            bellman: v(1),
            Wc: if weights { v(21) } else { Vec::new() },
            Wa: if weights { v(21) } else { Vec::new() },
            guard: v(1),
        }
    }
}

/// The outcome of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutput {
    /// metrics
    pub metrics: Metrics,
    /// recording, if asked
    pub recording: Option<Recording>,
    /// ideal weights, where the controller has weights
    pub W_star: Option<Weights>,
}

const BIG: f64 = 1e6;

/// Most steps a recorded run may have (about 4 GB of time series).
pub const MAX_RECORDED_STEPS: usize = 5_000_000;

#[inline]
fn all_finite_bounded(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite() && x.abs() < BIG)
}

/// Run `scn` with `ctrl` (reset first). `W_star`: the ideal weights for the
/// weight-error metrics, if the controller has weights.
pub fn run<C: Controller>(
    scn: &Scenario<'_>,
    ctrl: &mut C,
    W_star: Option<Weights>,
    record: bool,
) -> Result<RunOutput, Error> {
    scn.validate()?;
    let plant = Plant::new(scn.plant)?;
    ctrl.reset();
    let n = scn.steps();
    if record && n > MAX_RECORDED_STEPS {
        // ~100 f64 a sample: refuse rather than let a huge allocation abort the process.
        return Err(Error::InvalidParameter {
            name: "duration",
            value: scn.duration,
            expected: "at most 5e6 steps (duration/dt) when the time series are recorded; run longer ones with record=False",
        });
    }
    let dt = scn.dt;
    let mut rng = Rng::new(derive_seed(scn.seed, 1));
    let has_w = ctrl.weights().is_some();
    let mut rec = if record {
        Some(Recording::with_capacity(n + 1, has_w))
    } else {
        None
    };
    let mut acc = MetricsAccumulator::new(n, dt, W_star, has_w);
    let mut x = scn.x0;
    let mut grid = ExoGrid::new(scn);
    let mut exo0 = grid.next_exo();
    let mut last = StepInfo::default();
    for k in 0..=n {
        let t = k as f64 * dt;
        plant.check_exo(t, &exo0)?;
        let info: StepInfo = ctrl.step(t, &x);
        if !all_finite_bounded(info.tau.as_slice()) {
            return Err(Error::Diverged {
                t,
                step: k,
                quantity: "wheel torque",
            });
        }
        let weights = ctrl.weights();
        if let Some((wc, wa)) = weights {
            if !(all_finite_bounded(wc.as_slice()) && all_finite_bounded(wa.as_slice())) {
                return Err(Error::Diverged {
                    t,
                    step: k,
                    quantity: "critic/actor weights",
                });
            }
        }
        let noise = if scn.noise_std > 0.0 {
            Wheels::from_fn(|_, _| rng.normal() * scn.noise_std)
        } else {
            Wheels::zeros()
        };
        let tau_ext = noise + scn.tau_ext;
        acc.push(t, &info, weights);
        if let Some(r) = rec.as_mut() {
            let rs = scn.reference.eval(t);
            let wd = plant.wheels(&x, &info.tau, &tau_ext, &exo0);
            let d = plant.lumped_disturbance(&x, &info.tau, &tau_ext, &exo0);
            r.t.push(t);
            r.x.extend_from_slice(x.as_slice());
            r.x_ref.extend_from_slice(rs.q.as_slice());
            r.x_ref.extend_from_slice(rs.qd.as_slice());
            r.tau.extend_from_slice(info.tau.as_slice());
            r.F_ff.extend_from_slice(info.F_ff.as_slice());
            r.F_rl.extend_from_slice(info.F_rl.as_slice());
            r.chi.extend_from_slice(info.chi.as_slice());
            r.d_true.extend_from_slice(d.as_slice());
            r.loads.extend_from_slice(wd.loads.as_slice());
            r.slip.extend_from_slice(wd.slip.as_slice());
            r.com.extend_from_slice(exo0.c.as_slice());
            r.mass.push(exo0.mb);
            r.bellman.push(info.bellman);
            r.guard.push(if info.guard_rejected { 1.0 } else { 0.0 });
            if let Some((wc, wa)) = weights {
                r.Wc.extend_from_slice(wc.as_slice());
                r.Wa.extend_from_slice(wa.as_slice());
            }
        }
        if k == n {
            last = info;
            break;
        }
        let exo_half = grid.next_exo();
        // A sampled profile's cubic can overshoot between samples: check the midpoint too.
        plant.check_exo(t + 0.5 * dt, &exo_half)?;
        let exo1 = grid.next_exo();
        x = plant.step(&x, &info.tau, &tau_ext, [&exo0, &exo_half, &exo1], dt);
        if !all_finite_bounded(x.as_slice()) {
            return Err(Error::Diverged {
                t,
                step: k,
                quantity: "state",
            });
        }
        exo0 = exo1;
    }
    Ok(RunOutput {
        metrics: acc.finish_with_last(Some(&last)),
        recording: rec,
        W_star,
    })
}

/// The paper's Section 4.2 cases with fmwr's defaults, for Rust users, benches and
/// examples (the Python `Scenario.case1()`/`case2()` build the same scenarios).
pub mod presets {
    use super::Scenario;
    use crate::dynamics::{State, Wheels};
    use crate::plant::PlantConfig;
    use crate::profile::{Signal, Sine, MAX_TERMS};
    use crate::reference::Reference;
    use crate::wheel_ground::WheelGround;
    use crate::RobotParams;
    use core::f64::consts::FRAC_PI_2;

    const fn sin(amp: f64, omega: f64) -> Sine {
        Sine {
            amp,
            omega,
            phase: 0.0,
        }
    }
    const fn cos(amp: f64, omega: f64) -> Sine {
        Sine {
            amp,
            omega,
            phase: FRAC_PI_2,
        }
    }
    const fn sines(offset: f64, first: &[Sine]) -> Signal<'static> {
        let mut terms = [Sine {
            amp: 0.0,
            omega: 0.0,
            phase: 0.0,
        }; MAX_TERMS];
        let mut i = 0;
        while i < first.len() {
            terms[i] = first[i];
            i += 1;
        }
        Signal::Sines {
            offset,
            terms,
            n: first.len(),
        }
    }

    /// Initial state of eq. (54).
    pub const X0: [f64; 6] = [1.5, 1.5, 1.4, 0.0, 0.0, 0.0];
    /// Slip level ρ0(t) = 0.1 + 0.05 sin(0.5 t) (the paper gives none).
    pub const SLIP: Signal<'static> = sines(0.1, &[sin(0.05, 0.5)]);
    /// COM x(t) of eq. (44) (m).
    pub const COM_X_CASE2: Signal<'static> =
        sines(0.0, &[sin(0.05, 0.8), cos(0.025, 1.5), sin(0.03, 2.5)]);
    /// COM y(t) of eq. (44) (m).
    pub const COM_Y_CASE2: Signal<'static> = sines(
        0.0,
        &[
            sin(0.03, 0.3),
            cos(0.06, 1.2),
            sin(0.05, 2.8),
            cos(0.02, 3.5),
        ],
    );
    /// Body mass of Case 2, 12 + 3 sin(0.5 t) kg (eq. 56; frequency not given).
    pub const MASS_CASE2: Signal<'static> = sines(12.0, &[sin(3.0, 0.5)]);

    /// Case 1: COM fixed at (0.15, 0.15) m, slip, no disturbance torque; 50 s at 1 kHz.
    pub fn case1() -> Scenario<'static> {
        let params = RobotParams::default();
        Scenario {
            plant: PlantConfig {
                params,
                wheel_ground: WheelGround::default_cases(),
                com_dynamics: true,
            },
            reference: Reference::default(),
            x0: State::from_row_slice(&X0),
            com: [Signal::constant(0.15), Signal::constant(0.15)],
            mass: Signal::constant(params.mb),
            slip: SLIP,
            noise_std: 0.0,
            tau_ext: Wheels::zeros(),
            duration: 50.0,
            dt: 1e-3,
            seed: 0,
        }
    }

    /// Case 2: COM of eq. (44), Δm = 3 kg, Gaussian torque noise (std 1.5 N·m), slip.
    pub fn case2() -> Scenario<'static> {
        Scenario {
            com: [COM_X_CASE2, COM_Y_CASE2],
            mass: MASS_CASE2,
            noise_std: 1.5,
            ..case1()
        }
    }
}
