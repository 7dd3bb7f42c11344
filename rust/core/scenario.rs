//! A scenario and its full plant, stepped one control period at a time
//! (heap-free; the closed loop and the open-loop rollouts of [`crate::sim`] are
//! both made of [`ScenarioPlant`] steps).
//!
//! Per step k (t = k Δt): the torques are held over [t, t + Δt]; the Gaussian
//! disturbance torque is drawn once per step and held (docs/decisions.md,
//! decision 8); the plant advances by one RK4 step with the COM, mass and slip
//! profiles evaluated at t, t + Δt/2, t + Δt on the half-step grid (decision 36), and the COM
//! is checked against the footprint at every one of those points.

use crate::math::{wide, Real};

use crate::actuator::Actuator;
use crate::dynamics::{wheel_speeds, State, Vec2, Vec3, Wheels};
use crate::error::{non_negative, positive, Error};
use crate::plant::{Exo, Plant, PlantConfig};
use crate::profile::{Grid, Signal};
use crate::reference::{RefSample, Reference};
use crate::rng::{derive_seed, Rng, STREAM_NOISE};
use crate::sensor::Sensor;
use crate::trajectory::Trajectory;
use crate::wheel_losses::Drive;

/// Most steps (duration/dt) a scenario may have.
pub const MAX_STEPS: usize = 100_000_000;

/// The step count N = round(duration / dt) (half away from zero), the one rule
/// every layer uses. Refused unless both are finite and > 0, the ratio is finite
/// (`duration = 1e308, dt = 1e-3` overflows to ∞), `dt <= duration` and
/// N <= [`MAX_STEPS`] (docs/decisions.md, decision 57).
pub fn steps_of(duration: Real, dt: Real) -> Result<usize, Error> {
    positive("duration", duration)?;
    positive("dt", dt)?;
    let n = duration / dt;
    // `n + 0.5 > MAX_STEPS + 0.5` also catches ∞ (and NaN, which positive() excludes).
    if !(n.is_finite() && n + 0.5 < MAX_STEPS as Real + 1.0) {
        // Either field can be the culprit (duration = 1e308, or dt = 5e-324): name both.
        return Err(Error::InvalidParameter {
            name: "duration / dt",
            value: n,
            expected: "a finite number of steps, at most 1e8",
        });
    }
    Ok((n + 0.5) as usize)
}

/// A state, torque or weight is "diverged" once non-finite or this large
/// (docs/decisions.md, decision 37).
pub const DIVERGED_ABOVE: Real = 1e6;

/// Every entry finite and below [`DIVERGED_ABOVE`] in modulus.
#[inline]
pub fn all_finite_bounded(v: &[Real]) -> bool {
    v.iter().all(|x| x.is_finite() && x.abs() < DIVERGED_ABOVE)
}

/// Has the true state `x` run away from the reference sample `r`: a position error
/// `‖(x − xr, y − yr)‖` past `max_error` or a speed `‖(ẋ, ẏ)‖` past `max_speed`
/// (docs/decisions.md, decision 69)? The [`Error::Diverged`] quantity if so.
#[inline]
pub fn runaway(max_error: Real, max_speed: Real, x: &State, r: &RefSample) -> Option<&'static str> {
    let (ex, ey) = (x[0] - r.q[0], x[1] - r.q[1]);
    // A NaN error or speed counts as run away.
    let (e2, v2) = (ex * ex + ey * ey, x[3] * x[3] + x[4] * x[4]);
    if e2.is_nan() || e2 > max_error * max_error {
        return Some(crate::error::RUNAWAY_ERROR);
    }
    if v2.is_nan() || v2 > max_speed * max_speed {
        return Some(crate::error::RUNAWAY_SPEED);
    }
    None
}

/// A closed-loop scenario. Borrowed sample profiles keep it heap-free.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scenario<'a> {
    /// plant
    pub plant: PlantConfig,
    /// reference trajectory (unused when `trajectory` is set)
    pub reference: Reference,
    /// a sampled reference, which replaces `reference` when set (docs/decisions.md,
    /// decision 52): the closed loop tracks [`Scenario::reference_at`]
    pub trajectory: Option<Trajectory<'a>>,
    /// initial state (eq. 54 by default)
    pub x0: State,
    /// COM x(t), y(t) in the body frame (m)
    pub com: [Signal<'a>; 2],
    /// body mass mb(t) (kg)
    pub mass: Signal<'a>,
    /// slip level ρ0(t)
    pub slip: Signal<'a>,
    /// std of the Gaussian disturbance torque per wheel (N·m)
    pub noise_std: Real,
    /// constant external disturbance torque per wheel (N·m)
    pub tau_ext: Wheels,
    /// duration (s)
    pub duration: Real,
    /// step (s)
    pub dt: Real,
    /// seed of the noise
    pub seed: u64,
    /// the wheel actuators between the command and the plant (decision 66)
    pub actuator: Actuator,
    /// what the controller sees (decision 70)
    pub sensor: Sensor,
    /// what a wheel command is and what a motor does at zero command (decisions 74, 75)
    pub drive: Drive,
    /// control period (s), a whole multiple of `dt`; 0: every plant step (decision 70)
    pub control_dt: Real,
    /// a run whose position error `‖(x − xr, y − yr)‖` exceeds this (m) has run away
    /// (decision 69)
    pub max_error: Real,
    /// a run whose speed `‖(ẋ, ẏ)‖` exceeds this (m/s) has run away (decision 69)
    pub max_speed: Real,
}

/// Default [`Scenario::max_error`] (m): the paper's cases start 1.6 m off and no healthy
/// run of theirs goes further (docs/motors.md).
pub const MAX_ERROR: Real = 10.0;
/// Default [`Scenario::max_speed`] (m/s): the fastest healthy run of the paper's cases
/// peaks at 7.5 m/s (the RISE transient from eq. (54)'s initial state).
pub const MAX_SPEED: Real = 25.0;

impl<'a> Scenario<'a> {
    /// Range checks, incl. the COM at t = 0 and a sinusoidal COM whose bound exceeds the footprint.
    pub fn validate(&self) -> Result<(), Error> {
        self.plant.params.validate()?;
        self.plant.wheel_ground.validate()?;
        self.plant.wheel_losses.validate()?;
        self.reference.validate()?;
        // A Trajectory is validated when it is made; nothing here can be out of range.
        for v in self.x0.iter() {
            crate::error::finite("x0", *v)?;
        }
        non_negative("noise_std", self.noise_std)?;
        for v in self.tau_ext.iter() {
            crate::error::finite("tau_ext", *v)?;
        }
        positive("duration", self.duration)?;
        positive("dt", self.dt)?;
        self.actuator.validate()?;
        self.sensor.validate()?;
        self.drive.validate()?;
        positive("max_error", self.max_error)?;
        positive("max_speed", self.max_speed)?;
        if !(self.control_dt == 0.0 || self.control_stride().is_some()) {
            return Err(Error::InvalidParameter {
                name: "control_dt",
                value: self.control_dt,
                expected: "0 (every plant step) or a whole multiple of dt, at most 1000 dt",
            });
        }
        if self.dt > self.duration {
            return Err(Error::InvalidParameter {
                name: "dt",
                value: self.dt,
                expected: "<= duration",
            });
        }
        steps_of(self.duration, self.dt)?;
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

    /// Number of steps N = round(duration / dt) (half away from zero); 0 for a
    /// scenario [`Scenario::validate`] refuses (see [`steps_of`]).
    pub fn steps(&self) -> usize {
        steps_of(self.duration, self.dt).unwrap_or(0)
    }

    /// The controller's step (s): `control_dt`, or `dt` when it is 0. A controller for
    /// this scenario is built with it.
    pub fn control_period(&self) -> Real {
        if self.control_dt == 0.0 {
            self.dt
        } else {
            self.control_dt
        }
    }

    /// Plant steps per control step: `control_dt / dt` (1 for `control_dt = 0`), None
    /// unless a whole number in `[1, 1000]` (to 1e-9).
    pub fn control_stride(&self) -> Option<usize> {
        if self.control_dt == 0.0 {
            return Some(1);
        }
        let m = self.control_dt / self.dt;
        let n = crate::math::round(m);
        (m.is_finite() && (1.0..=1000.0).contains(&n) && (m - n).abs() <= 1e-9 * n)
            .then_some(n as usize)
    }

    /// What the closed loop tracks at time `t`: the sampled reference if there is
    /// one, else the analytic `reference`.
    #[inline]
    pub fn reference_at(&self, t: f64) -> RefSample {
        match &self.trajectory {
            Some(tr) => tr.eval(t),
            None => self.reference.eval(t),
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

/// A scenario's four exogenous profiles, lent to a step: COM x, COM y, body mass, slip level.
pub type Profiles<'p, 'a> = [&'p Signal<'a>; 4];

/// The profiles of `scn`.
#[inline]
pub fn profiles<'p, 'a>(scn: &'p Scenario<'a>) -> Profiles<'p, 'a> {
    [&scn.com[0], &scn.com[1], &scn.mass, &scn.slip]
}

/// The scenario's profiles on the half-step grid `j Δt/2` (see [`crate::profile::GridSignal`]):
/// the grids' running state only; the profiles are lent by the scenario at each call.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ExoGrid {
    com: [Grid; 2],
    mass: Grid,
    slip: Grid,
}

impl ExoGrid {
    fn new(scn: &Scenario<'_>) -> Self {
        let h = 0.5 * scn.dt;
        Self {
            com: [Grid::new(&scn.com[0], h), Grid::new(&scn.com[1], h)],
            mass: Grid::new(&scn.mass, h),
            slip: Grid::new(&scn.slip, h),
        }
    }

    #[inline]
    fn next_exo(&mut self, scn: &Scenario<'_>) -> Exo {
        self.next_exo_of(&profiles(scn))
    }

    #[inline]
    fn next_exo_of(&mut self, p: &Profiles<'_, '_>) -> Exo {
        let cx = self.com[0].next_value(p[0]);
        let cy = self.com[1].next_value(p[1]);
        Exo {
            c: Vec2::new(cx.v, cy.v),
            cd: Vec2::new(cx.d, cy.d),
            cdd: Vec2::new(cx.dd, cy.dd),
            mb: self.mass.next_value(p[2]).v,
            rho0: self.slip.next_value(p[3]).v,
        }
    }
}

crate::fields!(Scenario<'_>, "Scenario" {
    "com_dynamics" => plant.com_dynamics,
    "x0" => x0,
    "noise_std" => noise_std,
    "tau_ext" => tau_ext,
    "duration" => duration,
    "dt" => dt,
    "control_dt" => control_dt,
    "max_error" => max_error,
    "max_speed" => max_speed,
});

impl Scenario<'_> {
    /// The keys of the scenario's parts, which have tables or schemas of their own.
    pub const PART_KEYS: &'static [&'static str] = &[
        "params",
        "wheel_ground",
        "reference",
        "com_x",
        "com_y",
        "mass",
        "slip",
        "actuator",
        "sensor",
        "wheel_losses",
        "drive",
    ];
}

impl Default for Scenario<'_> {
    /// [`presets::defaults`].
    fn default() -> Self {
        presets::defaults()
    }
}

/// What the plant sees over one step, at its start: for logging and for the
/// step-it-yourself user who asks what the last step did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepDetail {
    /// wheel normal loads (N)
    pub loads: Wheels,
    /// wheel slip ratios
    pub slip: Wheels,
    /// torques that reach the ground after slip and friction (N·m)
    pub tau_eff: Wheels,
    /// true lumped disturbance `M0 q̈ − B τ` relative to the nominal model (N, N, N·m)
    pub d_true: Vec3,
    /// Gaussian disturbance torques drawn for the step (N·m)
    pub noise: Wheels,
    /// COM in the body frame (m)
    pub com: Vec2,
    /// body mass (kg)
    pub mass: Real,
    /// the torque the actuators applied over the step (N·m)
    pub tau_applied: Wheels,
}

/// The full plant of a scenario with its own time, state and noise stream,
/// advanced one step of `dt` at a time under the torques the caller gives.
///
/// It owns everything a step needs: the step index `k` (time `t = k Δt`), the
/// state, the exogenous inputs at `t`, the profiles on the half-step grid, the
/// seeded noise stream (stream [`STREAM_NOISE`] of the seed) and the noise drawn
/// for the current step. A step checks the COM at `t + Δt/2` and `t + Δt` and
/// the state after it. After an error, [`ScenarioPlant::reset`] before stepping on.
/// It borrows the scenario's sample profiles; an owner of the samples keeps a
/// [`ScenarioPlantState`] beside them instead, which borrows nothing.
///
/// ```
/// use fmwr_core::scenario::{presets, ScenarioPlant};
/// use fmwr_core::Wheels;
/// let scn = presets::case2();
/// let mut plant = ScenarioPlant::new(&scn).unwrap();
/// let tau = Wheels::new(-0.1, -0.1, 0.1, 0.1);
/// for _ in 0..100 {
///     let d = plant.detail(&tau); // loads, slip, true disturbance of this step
///     assert!(d.loads.sum() > 0.0);
///     plant.step(&tau).unwrap();
/// }
/// assert!((plant.t() - 0.1).abs() < 1e-12);
/// let x = *plant.x();
/// plant.reset(scn.seed).unwrap();
/// for _ in 0..100 {
///     plant.step(&tau).unwrap();
/// }
/// assert_eq!(*plant.x(), x); // same seed, same bits
/// ```
#[derive(Debug, Clone)]
pub struct ScenarioPlant<'a> {
    scn: Scenario<'a>,
    state: ScenarioPlantState,
}

impl<'a> ScenarioPlant<'a> {
    /// The plant of `scn` (validated) at `t = 0`, its noise seeded by `scn.seed`.
    pub fn new(scn: &Scenario<'a>) -> Result<Self, Error> {
        Ok(Self {
            scn: *scn,
            state: ScenarioPlantState::new(scn)?,
        })
    }

    /// Back to `t = 0` and `x0`, the noise seeded by `seed`.
    pub fn reset(&mut self, seed: u64) -> Result<(), Error> {
        self.scn.seed = seed;
        self.state.reset(&self.scn, seed)
    }

    /// Time `t = k Δt` (s).
    #[inline]
    pub fn t(&self) -> f64 {
        self.state.t()
    }

    /// Step index `k`.
    #[inline]
    pub fn k(&self) -> usize {
        self.state.k()
    }

    /// State at `t`.
    #[inline]
    pub fn x(&self) -> &State {
        self.state.x()
    }

    /// Exogenous inputs (COM, mass, slip level) at `t`.
    #[inline]
    pub fn exo(&self) -> &Exo {
        self.state.exo()
    }

    /// The Gaussian disturbance torques drawn for the step from `t` (N·m).
    #[inline]
    pub fn noise(&self) -> &Wheels {
        self.state.noise()
    }

    /// The whole external torque of the step from `t`: noise plus the constant `tau_ext` (N·m).
    #[inline]
    pub fn disturbance(&self) -> Wheels {
        self.state.disturbance()
    }

    /// The scenario (with the seed of the last reset).
    pub fn scenario(&self) -> &Scenario<'a> {
        &self.scn
    }

    /// The plant model.
    pub fn plant(&self) -> &Plant {
        self.state.plant()
    }

    /// The running state, which borrows nothing.
    pub fn state(&self) -> &ScenarioPlantState {
        &self.state
    }

    /// What the step from `t` under `tau` sees at its start (does not step).
    pub fn detail(&self, tau: &Wheels) -> StepDetail {
        self.state.detail(tau)
    }

    /// [`ScenarioPlant::step`], returning what the step saw at its start
    /// ([`ScenarioPlant::detail`]) — the "loads, slip, true disturbance of the last
    /// step" a caller stepping the plant itself asks for.
    pub fn step_with_detail(&mut self, tau: &Wheels) -> Result<StepDetail, Error> {
        self.state.step_with_detail(&self.scn, tau)
    }

    /// [`ScenarioPlant::step`], writing what the step saw at its start to `seen`
    /// (see [`ScenarioPlantState::step_seeing`]).
    #[inline]
    pub fn step_seeing(&mut self, tau: &Wheels, seen: &mut StepDetail) -> Result<&State, Error> {
        self.state.step_seeing(&profiles(&self.scn), tau, seen)
    }

    /// Advance one step of `dt` with `tau` (N·m) held, and return the new state.
    ///
    /// Errors: the COM leaves the footprint or the mass reaches 0 at `t + Δt/2` or
    /// `t + Δt` (a sampled profile's cubic can overshoot between samples); the state
    /// becomes non-finite or exceeds [`DIVERGED_ABOVE`] ([`Error::Diverged`] with the
    /// `t` and `k` of the step's start).
    #[inline]
    pub fn step(&mut self, tau: &Wheels) -> Result<&State, Error> {
        self.state.step(&self.scn, tau)
    }
}

/// The start of a step: the state, exogenous inputs and noise at `t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepStart {
    /// state
    pub x: State,
    /// exogenous inputs
    pub exo: Exo,
    /// the Gaussian disturbance torques drawn for the step (N·m)
    pub noise: Wheels,
    /// the torque the actuators applied over the step before (their lag's state)
    pub applied: Wheels,
}

/// The running state of a [`ScenarioPlant`] without its scenario: time, state,
/// exogenous inputs, profile grids and noise stream. It borrows nothing, so an
/// owner of a scenario's samples keeps it beside them and lends the scenario at
/// each step — which must be the scenario it was made with (the configuration is
/// read from it at every step; only the running state lives here).
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioPlantState {
    plant: Plant,
    tau_ext: Wheels,
    noise_std: Real,
    dt: Real,
    grid: ExoGrid,
    rng: Rng,
    seed: u64,
    k: usize,
    x: State,
    exo: Exo,
    noise: Wheels,
    actuator: Actuator,
    drive: Drive,
    /// the torque applied over the last step (the lag's state)
    applied: Wheels,
    /// the actuators cut the command of the last step
    saturated: bool,
    /// what they accepted of it (the command cut by their limits, before the lag)
    accepted: Wheels,
}

impl ScenarioPlantState {
    /// The plant of `scn` (validated) at `t = 0`, its noise seeded by `scn.seed`.
    pub fn new(scn: &Scenario<'_>) -> Result<Self, Error> {
        scn.validate()?;
        let plant = Plant::new(scn.plant)?;
        let mut grid = ExoGrid::new(scn);
        let exo = grid.next_exo(scn);
        let mut sp = Self {
            plant,
            tau_ext: scn.tau_ext,
            noise_std: scn.noise_std,
            dt: scn.dt,
            grid,
            rng: Rng::new(0),
            seed: scn.seed,
            k: 0,
            x: scn.x0,
            exo,
            noise: Wheels::zeros(),
            actuator: scn.actuator,
            drive: scn.drive,
            applied: Wheels::zeros(),
            saturated: false,
            accepted: Wheels::zeros(),
        };
        sp.reset(scn, scn.seed)?;
        Ok(sp)
    }

    /// Back to `t = 0` and `scn.x0`, the noise seeded by `seed`.
    pub fn reset(&mut self, scn: &Scenario<'_>, seed: u64) -> Result<(), Error> {
        self.seed = seed;
        self.grid = ExoGrid::new(scn);
        self.rng = Rng::new(derive_seed(seed, STREAM_NOISE));
        self.k = 0;
        self.x = scn.x0;
        self.exo = self.grid.next_exo(scn);
        self.plant.check_exo(0.0, &self.exo)?;
        self.noise = self.draw_noise();
        self.applied = Wheels::zeros();
        self.saturated = false;
        self.accepted = Wheels::zeros();
        Ok(())
    }

    /// What the actuators accepted of the last step's command: the command cut by
    /// their limits, before the lag (N·m) — what a controller's anti-windup is told.
    #[inline]
    pub fn accepted(&self) -> &Wheels {
        &self.accepted
    }

    /// Are the actuators the ideal ones (the command is applied unchanged)?
    #[inline]
    pub fn actuated(&self) -> bool {
        !self.actuator.is_ideal()
    }

    /// The torque the actuators applied over the last step (N·m; zero before the first).
    #[inline]
    pub fn applied(&self) -> &Wheels {
        &self.applied
    }

    /// Did the actuators cut the command of the last step?
    #[inline]
    pub fn saturated(&self) -> bool {
        self.saturated
    }

    /// What the actuators apply over a step from `start` under the command `tau`.
    #[inline]
    fn actuate(&self, start: &StepStart, tau: &Wheels) -> crate::actuator::Output {
        if !self.drive.is_passthrough() {
            return self.drive_and_actuate(start, tau);
        }
        if self.actuator.is_ideal() {
            return crate::actuator::Output {
                tau: *tau,
                accepted: *tau,
                saturated: false,
            };
        }
        let p = self.plant.params();
        let x = &start.x;
        let theta_dot = wheel_speeds(x[2], p.r, p.L(), &Vec3::new(x[3], x[4], x[5]));
        self.actuator
            .output(tau, &theta_dot, &start.applied, self.dt)
    }

    /// [`ScenarioPlantState::actuate`] for a command that is not a torque, or a motor
    /// that brakes at zero command: the drive's torque, then the actuator.
    fn drive_and_actuate(&self, start: &StepStart, cmd: &Wheels) -> crate::actuator::Output {
        let p = self.plant.params();
        let x = &start.x;
        let theta_dot = wheel_speeds(x[2], p.r, p.L(), &Vec3::new(x[3], x[4], x[5]));
        let tau = self.drive.torques(cmd, &theta_dot);
        self.actuator
            .output(&tau, &theta_dot, &start.applied, self.dt)
    }

    #[inline]
    fn draw_noise(&mut self) -> Wheels {
        let std = self.noise_std;
        if std > 0.0 {
            Wheels::from_fn(|_, _| self.rng.normal() * std)
        } else {
            Wheels::zeros()
        }
    }

    /// The seed of the last reset.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Time `t = k Δt` (s).
    #[inline]
    pub fn t(&self) -> f64 {
        self.k as f64 * wide(self.dt)
    }

    /// Step index `k`.
    #[inline]
    pub fn k(&self) -> usize {
        self.k
    }

    /// State at `t`.
    #[inline]
    pub fn x(&self) -> &State {
        &self.x
    }

    /// Exogenous inputs (COM, mass, slip level) at `t`.
    #[inline]
    pub fn exo(&self) -> &Exo {
        &self.exo
    }

    /// The Gaussian disturbance torques drawn for the step from `t` (N·m).
    #[inline]
    pub fn noise(&self) -> &Wheels {
        &self.noise
    }

    /// The whole external torque of the step from `t`: noise plus the constant `tau_ext` (N·m).
    #[inline]
    pub fn disturbance(&self) -> Wheels {
        self.noise + self.tau_ext
    }

    /// The plant model.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// What the step from `t` under `tau` sees at its start (does not step).
    pub fn detail(&self, tau: &Wheels) -> StepDetail {
        self.detail_from(&self.start(), tau)
    }

    /// What the step from `t` starts from, kept to ask [`ScenarioPlantState::detail_from`]
    /// about it after it was taken.
    #[inline]
    pub fn start(&self) -> StepStart {
        StepStart {
            x: self.x,
            exo: self.exo,
            noise: self.noise,
            applied: self.applied,
        }
    }

    /// What a step from `start` under `tau` saw at its start.
    pub fn detail_from(&self, start: &StepStart, tau: &Wheels) -> StepDetail {
        let tau_applied = self.actuate(start, tau).tau;
        let tau = &tau_applied;
        let ext = start.noise + self.tau_ext;
        let wd = self.plant.wheels(&start.x, tau, &ext, &start.exo);
        StepDetail {
            loads: wd.loads,
            slip: wd.slip,
            tau_eff: wd.tau_eff,
            d_true: self
                .plant
                .lumped_disturbance(&start.x, tau, &ext, &start.exo),
            noise: start.noise,
            com: start.exo.c,
            mass: start.exo.mb,
            tau_applied,
        }
    }

    /// [`ScenarioPlantState::step`], returning what the step saw at its start.
    pub fn step_with_detail(
        &mut self,
        scn: &Scenario<'_>,
        tau: &Wheels,
    ) -> Result<StepDetail, Error> {
        let mut d = StepDetail::default();
        self.step_seeing(&profiles(scn), tau, &mut d)?;
        Ok(d)
    }

    /// [`ScenarioPlantState::step_with_profiles`], writing what the step saw at its
    /// start ([`ScenarioPlantState::detail`]) to `seen` — from the integrator's first
    /// stage, not by evaluating the dynamics again. `seen` is written also when the
    /// step then diverges ([`Error::Diverged`]); not when the COM check at `t + Δt/2`
    /// refuses it.
    #[inline(never)]
    pub fn step_seeing(
        &mut self,
        profiles: &Profiles<'_, '_>,
        tau: &Wheels,
        seen: &mut StepDetail,
    ) -> Result<&State, Error> {
        self.advance(profiles, tau, Some(seen))
    }

    /// [`ScenarioPlant::step`] for the scenario `scn` this state was made with.
    #[inline]
    pub fn step(&mut self, scn: &Scenario<'_>, tau: &Wheels) -> Result<&State, Error> {
        self.step_with_profiles(&profiles(scn), tau)
    }

    /// [`ScenarioPlantState::step`] given only the scenario's profiles (all a step reads
    /// of it besides what this state keeps), for an owner that lends them without
    /// assembling a whole [`Scenario`].
    // Out of line: inlined into `sim::run`'s loop, the RK4 below is inlined
    // differently and the case runs take ~5 % longer (fewer instructions, more time).
    #[inline(never)]
    pub fn step_with_profiles(
        &mut self,
        profiles: &Profiles<'_, '_>,
        tau: &Wheels,
    ) -> Result<&State, Error> {
        self.advance(profiles, tau, None)
    }

    /// The step itself; `seen`: where to write what its first stage saw (a constant
    /// `None` compiles to the plain step).
    #[inline(always)]
    fn advance(
        &mut self,
        profiles: &Profiles<'_, '_>,
        tau: &Wheels,
        seen: Option<&mut StepDetail>,
    ) -> Result<&State, Error> {
        let t = self.t();
        let dt = self.dt;
        let out = self.actuate(&self.start(), tau);
        let exo_half = self.grid.next_exo_of(profiles);
        self.plant.check_exo(t + 0.5 * wide(dt), &exo_half)?;
        let exo1 = self.grid.next_exo_of(profiles);
        let (x, wd, d_true) = self.plant.step_seeing(
            &self.x,
            &out.tau,
            &self.disturbance(),
            [&self.exo, &exo_half, &exo1],
            dt,
        );
        if let Some(d) = seen {
            *d = StepDetail {
                loads: wd.loads,
                slip: wd.slip,
                tau_eff: wd.tau_eff,
                d_true,
                noise: self.noise,
                com: self.exo.c,
                mass: self.exo.mb,
                tau_applied: out.tau,
            };
        }
        if !all_finite_bounded(x.as_slice()) {
            return Err(Error::Diverged {
                t,
                step: self.k,
                quantity: "state",
            });
        }
        self.x = x;
        self.k += 1;
        self.applied = out.tau;
        self.saturated = out.saturated;
        self.accepted = out.accepted;
        self.exo = exo1;
        self.plant.check_exo(self.t(), &self.exo)?;
        self.noise = self.draw_noise();
        Ok(&self.x)
    }
}

#[cfg(feature = "std")]
impl crate::checkpoint::Checkpoint for ScenarioPlantState {
    fn save(&self, w: &mut crate::checkpoint::Writer) {
        w.tag("scenario_plant");
        w.f64(wide(self.dt));
        w.u64(self.seed);
        w.u64(self.k as u64);
        w.f64s(self.x.as_slice());
        let e = &self.exo;
        w.f64s(&[
            e.c[0], e.c[1], e.cd[0], e.cd[1], e.cdd[0], e.cdd[1], e.mb, e.rho0,
        ]);
        w.f64s(self.noise.as_slice());
        for g in self
            .grid
            .com
            .iter()
            .chain([&self.grid.mass, &self.grid.slip])
        {
            g.save(w);
        }
        self.rng.save(w);
        w.f64s(self.applied.as_slice());
        w.f64s(self.accepted.as_slice());
        w.u64(u64::from(self.saturated));
    }
    fn load(&mut self, r: &mut crate::checkpoint::Reader<'_>) -> Result<(), Error> {
        r.tag("scenario_plant")?;
        if crate::math::at(r.f64()?).to_bits() != self.dt.to_bits() {
            return r.tag("scenario_plant of another dt");
        }
        self.seed = r.u64()?;
        self.k = usize::try_from(r.u64()?).map_err(|_| Error::InvalidParameter {
            name: "state",
            value: Real::NAN,
            expected: "a checkpoint of this platform's step counter",
        })?;
        r.f64s(self.x.as_mut_slice())?;
        let mut e = [0.0; 8];
        r.f64s(&mut e)?;
        self.exo = Exo {
            c: Vec2::new(e[0], e[1]),
            cd: Vec2::new(e[2], e[3]),
            cdd: Vec2::new(e[4], e[5]),
            mb: e[6],
            rho0: e[7],
        };
        r.f64s(self.noise.as_mut_slice())?;
        let ExoGrid { com, mass, slip } = &mut self.grid;
        let [cx, cy] = com;
        for g in [cx, cy, mass, slip] {
            g.load(r)?;
        }
        self.rng.load(r)?;
        r.f64s(self.applied.as_mut_slice())?;
        r.f64s(self.accepted.as_mut_slice())?;
        self.saturated = r.u64()? == 1;
        Ok(())
    }
}

/// The paper's Section 4.2 cases with fmwr's defaults. The Python package reads
/// these (`Scenario()`, `Scenario.case1()`, `Scenario.case2()` are built from them).
pub mod presets {
    use super::Scenario;
    use crate::actuator::Actuator;
    use crate::dynamics::{State, Wheels};
    use crate::math::consts::FRAC_PI_2;
    use crate::math::Real;
    use crate::plant::PlantConfig;
    use crate::profile::{Signal, Sine};
    use crate::reference::Reference;
    use crate::sensor::Sensor;
    use crate::wheel_ground::WheelGround;
    use crate::RobotParams;

    const fn sin(amp: Real, omega: Real) -> Sine {
        Sine {
            amp,
            omega,
            phase: 0.0,
        }
    }
    const fn cos(amp: Real, omega: Real) -> Sine {
        Sine {
            amp,
            omega,
            phase: FRAC_PI_2,
        }
    }
    const fn sines(offset: Real, first: &[Sine]) -> Signal<'static> {
        Signal::from_terms(offset, first)
    }

    /// Initial state of eq. (54).
    pub const X0: [Real; 6] = [1.5, 1.5, 1.4, 0.0, 0.0, 0.0];
    /// Slip level ρ0(t) = 0.1 + 0.05 sin(0.5 t) (the paper gives none: docs/decisions.md, decision 29).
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
    /// Body mass of Case 2, 12 + 3 sin(0.5 t) kg (eq. 56; frequency not given: docs/decisions.md, decision 6).
    pub const MASS_CASE2: Signal<'static> = sines(12.0, &[sin(3.0, 0.5)]);

    /// The names [`by_name`] knows.
    pub const NAMES: [&str; 3] = ["default", "case1", "case2"];

    /// What every case starts from: the paper's robot, reference and initial
    /// state, the COM at the origin, a constant body mass, the default slip level,
    /// slip and friction on, no disturbance torque; 50 s at 1 kHz, seed 0.
    pub fn defaults() -> Scenario<'static> {
        let params = RobotParams::default();
        Scenario {
            plant: PlantConfig {
                params,
                wheel_ground: WheelGround::default_cases(),
                com_dynamics: true,
                wheel_losses: crate::wheel_losses::WheelLosses::none(),
            },
            reference: Reference::default(),
            trajectory: None,
            x0: State::from_row_slice(&X0),
            com: [Signal::constant(0.0), Signal::constant(0.0)],
            mass: Signal::constant(params.mb),
            slip: SLIP,
            noise_std: 0.0,
            tau_ext: Wheels::zeros(),
            duration: 50.0,
            dt: 1e-3,
            seed: 0,
            actuator: Actuator::ideal(),
            sensor: Sensor::exact(),
            drive: crate::wheel_losses::Drive::torque(),
            control_dt: 0.0,
            max_error: super::MAX_ERROR,
            max_speed: super::MAX_SPEED,
        }
    }

    /// Case 1: COM fixed at (0.15, 0.15) m (eq. 55), slip, no disturbance torque.
    pub fn case1() -> Scenario<'static> {
        Scenario {
            com: [Signal::constant(0.15), Signal::constant(0.15)],
            ..defaults()
        }
    }

    /// Case 2: COM of eq. (44), Δm = 3 kg, Gaussian torque noise (std 1.5 N·m), slip.
    pub fn case2() -> Scenario<'static> {
        Scenario {
            com: [COM_X_CASE2, COM_Y_CASE2],
            mass: MASS_CASE2,
            noise_std: 1.5,
            ..defaults()
        }
    }

    /// A preset by name (one of [`NAMES`]).
    pub fn by_name(name: &str) -> Option<Scenario<'static>> {
        match name {
            "default" => Some(defaults()),
            "case1" => Some(case1()),
            "case2" => Some(case2()),
            _ => None,
        }
    }
}
