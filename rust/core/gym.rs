//! A reinforcement-learning environment on the batch plant: N robots, each a full
//! plant ([`OwnedPlant`]) with an optional base controller ([`OwnedController`]) whose
//! torques the policy's action corrects (a residual), stepped together in one call.
//!
//! One environment step of robot `i`:
//!
//! 1. the action `a ∈ [−1, 1]⁴` (clipped) is scaled by the env's torque limit
//!    `τmax`: `τ = τmax a` (torque mode), or `τ = τbase + s τmax a` (residual mode,
//!    `s` = `residual_scale`, `τbase` the base controller's torques at each plant step);
//!    the total is clipped to `±τmax`;
//! 2. `frame_skip` plant steps of `dt`, the action held, the base controller stepped at
//!    every plant step (it runs at the plant's rate, as in [`crate::sim`]);
//! 3. reward `−Σ (eᵀQe + τᵀRτ) Δt` over those plant steps, `e = x − xr` at each
//!    step's start (the paper's cost, `Q`, `R` the actor–critic's defaults);
//! 4. terminated when the position error exceeds `error_bound` or the step failed
//!    (plant blew up, non-finite base torques); truncated after `episode_steps`.
//!
//! The observation is built from the state after the step (see [`observe`]). Each
//! robot depends only on its own data, so the results are the same bits for any
//! thread count (docs/gym.md; docs/decisions.md, decisions 76–80).

use crate::math::Real;

use crate::controller::{AcGains, ControllerSpec};
use crate::dynamics::{State, Wheels};
use crate::error::Error;
use crate::reference::RefSample;
use crate::stepping::{check_len, OwnedController, OwnedPlant, OwnedScenario, Threads};
use std::vec::Vec;

/// Entries of the observation without history or privileged data: body-frame position
/// error (2), sin and cos of the heading error (2), body-frame error rates (3),
/// body-frame reference velocity (3) and acceleration (3).
pub const BASE_OBS: usize = 13;
/// Privileged entries appended once: COM `cx`, `cy` (m), body mass `mb` (kg), slip `ρ0`.
pub const PRIVILEGED_OBS: usize = 4;
/// Largest history stack.
pub const MAX_HISTORY: usize = 64;

/// The environment's settings (the same for every robot of a batch, except the torque
/// limit, which domain randomisation may vary per robot).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvConfig {
    /// `τmax` (N·m): the action scale and the clip of the total torque
    pub torque_limit: Real,
    /// residual mode: the residual is `residual_scale · τmax · a`
    pub residual_scale: Real,
    /// plant steps per environment step (the action is held over them)
    pub frame_skip: usize,
    /// environment steps before truncation (0: the scenario's duration)
    pub episode_steps: usize,
    /// position error `‖(ex, ey)‖` (m) beyond which an episode terminates
    pub error_bound: Real,
    /// diagonal of `Q` on `e = x − xr` in the reward
    pub Q: [Real; 6],
    /// `R` on the wheel torques in the reward (`R I4`)
    pub R: Real,
    /// append the privileged entries (COM, mass, slip) to the observation
    pub privileged: bool,
    /// observations stacked, newest first (1: none)
    pub history: usize,
}

crate::fields!(EnvConfig, "EnvConfig" {
    "torque_limit" => torque_limit,
    "residual_scale" => residual_scale,
    "frame_skip" => frame_skip,
    "episode_steps" => episode_steps,
    "error_bound" => error_bound,
    "Q" => Q,
    "R" => R,
    "privileged" => privileged,
    "history" => history,
});

/// Default torque limit of the environment (N·m per wheel): above every torque the
/// RISE-based controllers command in Case 1 and Case 2 (51 N·m, `rise_ac` at the start
/// of Case 1, from the initial error of eq. (54)), so the residual with a zero action is
/// the base controller's closed loop (decision 77).
pub const DEFAULT_TORQUE_LIMIT: Real = 60.0;
/// Default position error that ends an episode (m): twice the initial error of the
/// paper's cases (1.58 m), which every controller that runs them stays under.
pub const DEFAULT_ERROR_BOUND: Real = 3.0;

impl Default for EnvConfig {
    fn default() -> Self {
        // The reward's weights are the actor–critic's: one definition of the paper's cost.
        let ac = AcGains::default();
        Self {
            torque_limit: DEFAULT_TORQUE_LIMIT,
            residual_scale: 0.1,
            frame_skip: 10,
            episode_steps: 0,
            error_bound: DEFAULT_ERROR_BOUND,
            Q: ac.Q,
            R: ac.R,
            privileged: false,
            history: 1,
        }
    }
}

impl EnvConfig {
    /// Range checks.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |name, value, expected| {
            Err(Error::InvalidParameter {
                name,
                value,
                expected,
            })
        };
        if !(self.torque_limit.is_finite() && self.torque_limit > 0.0) {
            return bad("torque_limit", self.torque_limit, "finite and > 0 N·m");
        }
        if !(self.residual_scale.is_finite() && self.residual_scale >= 0.0) {
            return bad("residual_scale", self.residual_scale, "finite and >= 0");
        }
        if self.frame_skip == 0 || self.frame_skip > 1_000_000 {
            return bad(
                "frame_skip",
                self.frame_skip as Real,
                "an integer in [1, 1000000]",
            );
        }
        if self.error_bound.is_nan() || self.error_bound <= 0.0 {
            return bad("error_bound", self.error_bound, "> 0 m (inf for none)");
        }
        if self.Q.iter().any(|q| !(q.is_finite() && *q >= 0.0)) {
            return bad("Q", Real::NAN, "6 finite numbers >= 0");
        }
        if !(self.R.is_finite() && self.R >= 0.0) {
            return bad("R", self.R, "finite and >= 0");
        }
        if self.history == 0 || self.history > MAX_HISTORY {
            return bad("history", self.history as Real, "an integer in [1, 64]");
        }
        Ok(())
    }

    /// Entries of one observation.
    pub fn obs_len(&self) -> usize {
        self.history * BASE_OBS + if self.privileged { PRIVILEGED_OBS } else { 0 }
    }
}

/// Why an episode ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Ending {
    /// still running
    Running,
    /// the position error passed `error_bound`
    ErrorBound,
    /// the plant or the base controller failed (the error)
    Failed(Error),
    /// `episode_steps` reached
    Truncated,
}

/// One robot: its plant, base controller and episode.
#[derive(Debug, Clone)]
pub struct Env {
    plant: OwnedPlant,
    base: Option<OwnedController>,
    torque_limit: Real,
    /// the plant's step (s)
    dt: Real,
    episode_steps: usize,
    steps: usize,
    /// the last `history` base observations, newest first
    history: Vec<Real>,
    /// torques of the last plant step
    tau: Wheels,
    ending: Ending,
}

/// The reference of `scn` at `t` (its sampled one if it has one).
#[inline]
fn reference_at(scn: &OwnedScenario, t: f64) -> RefSample {
    match scn.trajectory() {
        Some(tr) => tr.view().eval(t),
        None => scn.reference().eval(t),
    }
}

/// The base observation of state `x` against reference `r`: vectors of the inertial
/// frame rotated into the body frame of `x` (the policy sees its own robot's frame, so
/// a learned correction does not depend on where on the path the robot is).
pub fn observe(x: &State, r: &RefSample, out: &mut [Real; BASE_OBS]) {
    let (s, c) = x[2].sin_cos();
    // Rᵀ(φ) v: inertial → body
    let body = |vx: Real, vy: Real| (c * vx + s * vy, -s * vx + c * vy);
    let e = r.error_of(x);
    let (ex, ey) = body(e[0], e[1]);
    let (edx, edy) = body(e[3], e[4]);
    let (vx, vy) = body(r.qd[0], r.qd[1]);
    let (ax, ay) = body(r.qdd[0], r.qdd[1]);
    let (se, ce) = e[2].sin_cos();
    *out = [
        ex, ey, se, ce, edx, edy, e[5], vx, vy, r.qd[2], ax, ay, r.qdd[2],
    ];
}

impl Env {
    /// A robot on the plant `plant` (at its start), with an optional base controller
    /// (residual mode) and its own torque limit.
    pub fn new(
        plant: OwnedPlant,
        base: Option<OwnedController>,
        cfg: &EnvConfig,
        torque_limit: Real,
    ) -> Result<Self, Error> {
        cfg.validate()?;
        EnvConfig {
            torque_limit,
            ..*cfg
        }
        .validate()?;
        let view = plant.scenario().view();
        let episode_steps = if cfg.episode_steps > 0 {
            cfg.episode_steps
        } else {
            (view.steps() / cfg.frame_skip).max(1)
        };
        let dt = view.dt;
        let mut env = Self {
            plant,
            base,
            torque_limit,
            dt,
            episode_steps,
            steps: 0,
            history: vec![0.0; cfg.history * BASE_OBS],
            tau: Wheels::zeros(),
            ending: Ending::Running,
        };
        env.fill_history();
        Ok(env)
    }

    /// A robot built from a scenario, a plant seed and an optional base controller spec.
    pub fn build(
        scn: OwnedScenario,
        seed: u64,
        base: Option<&ControllerSpec>,
        cfg: &EnvConfig,
        torque_limit: Real,
    ) -> Result<Self, Error> {
        let view = scn.view();
        // The env steps the base controller every plant step on the true state (its
        // period is the agent's frame_skip); a scenario asking for another control
        // period or a sensor model would silently not get it.
        if view.control_stride() != Some(1) {
            return Err(Error::InvalidParameter {
                name: "scenario.control_dt",
                value: view.control_dt,
                expected: "0 or dt in an environment (its base controller steps every plant step; use frame_skip)",
            });
        }
        if !view.sensor.is_exact() {
            return Err(Error::NotApplicable {
                name: "scenario.sensor",
                applies: "fmwr.simulate and the sweep, not an environment (observations are exact)",
            });
        }
        // The agent's actions are wheel torques scaled to the torque limit.
        if view.drive.command != crate::wheel_losses::Command::Torque {
            return Err(Error::NotApplicable {
                name: "scenario.drive.command",
                applies: "fmwr.simulate, the sweep and the stepped plant, not an environment (its actions are wheel torques; use command 'torque')",
            });
        }
        let dt = view.dt;
        let ctl = match base {
            Some(spec) => Some(OwnedController::new(&spec.seeded(seed), &scn, dt)?),
            None => None,
        };
        Self::new(OwnedPlant::new(scn, seed)?, ctl, cfg, torque_limit)
    }

    /// Back to `t = 0` with the plant's noise seeded by `seed` (the scenario kept).
    pub fn reset(&mut self, seed: u64) -> Result<(), Error> {
        self.plant.reset(seed)?;
        if let Some(c) = self.base.as_mut() {
            c.reset();
        }
        self.steps = 0;
        self.tau = Wheels::zeros();
        self.ending = Ending::Running;
        self.fill_history();
        Ok(())
    }

    fn base_obs(&self) -> [Real; BASE_OBS] {
        let mut o = [0.0; BASE_OBS];
        let r = reference_at(self.plant.scenario(), self.plant.t());
        observe(self.plant.x(), &r, &mut o);
        o
    }

    /// The whole history filled with the current observation (at a reset).
    fn fill_history(&mut self) {
        let o = self.base_obs();
        for h in self.history.chunks_exact_mut(BASE_OBS) {
            h.copy_from_slice(&o);
        }
    }

    /// The observation into `out` (`obs_len` entries), as `f32`.
    #[allow(clippy::unnecessary_cast)] // the identity in the f32 build
    pub fn write_obs(&self, privileged: bool, out: &mut [f32]) {
        let n = self.history.len();
        for (o, v) in out[..n].iter_mut().zip(&self.history) {
            *o = *v as f32;
        }
        if privileged {
            let e = self.plant.state().exo();
            let p = [e.c[0], e.c[1], e.mb, e.rho0];
            for (o, v) in out[n..n + PRIVILEGED_OBS].iter_mut().zip(p) {
                *o = v as f32;
            }
        }
    }

    /// One environment step under action `a` (4 entries, clipped to [−1, 1]); returns
    /// the reward. After an ending, [`Env::reset`] before stepping on.
    pub fn step(&mut self, a: &[Real], cfg: &EnvConfig) -> Real {
        let mut act = [0.0; 4];
        for (o, v) in act.iter_mut().zip(a) {
            // NaN counts as 0: a policy's NaN must not reach the plant
            *o = if v.is_nan() { 0.0 } else { v.clamp(-1.0, 1.0) };
        }
        let lim = self.torque_limit;
        let mut cost = 0.0;
        let dt = self.dt;
        for _ in 0..cfg.frame_skip {
            let t = self.plant.t();
            let x = *self.plant.x();
            // e = x − xr as the base controller computed it (one reference evaluation)
            let (e, mut tau, base_tau) = match self.base.as_mut() {
                Some(c) => {
                    let info = c.step(t, &x);
                    let s = cfg.residual_scale * lim;
                    let tau = info.tau + Wheels::new(act[0], act[1], act[2], act[3]) * s;
                    (info.e, tau, info.tau)
                }
                None => (
                    reference_at(self.plant.scenario(), t).error_of(&x),
                    Wheels::new(act[0], act[1], act[2], act[3]) * lim,
                    Wheels::zeros(),
                ),
            };
            if tau.iter().any(|v| !v.is_finite()) {
                self.ending = Ending::Failed(Error::Diverged {
                    t,
                    step: self.plant.state().k(),
                    quantity: "wheel torque",
                });
                break;
            }
            // The env's motor limit (an exact no-op inside it: clamp returns the value).
            tau.apply(|v| *v = v.clamp(-lim, lim));
            let mut c = cfg.R * tau.dot(&tau);
            for i in 0..6 {
                c += cfg.Q[i] * e[i] * e[i];
            }
            cost += c * dt;
            self.tau = tau;
            if let Err(err) = self.plant.step(&tau) {
                self.ending = Ending::Failed(err);
                break;
            }
            // The base controller's anti-windup is told what the actuators cut, as in
            // sim::run: its own command plus the cut (the residual is not a cut).
            if let Some(c) = self.base.as_mut() {
                let st = self.plant.state();
                if st.actuated() {
                    c.set_applied(&(base_tau + (st.accepted() - tau)));
                }
            }
        }
        self.steps += 1;
        let o = self.base_obs();
        let n = self.history.len();
        self.history.copy_within(0..n - BASE_OBS, BASE_OBS);
        self.history[..BASE_OBS].copy_from_slice(&o);
        if self.ending == Ending::Running {
            if o[0].hypot(o[1]) > cfg.error_bound || o.iter().any(|v| !v.is_finite()) {
                self.ending = Ending::ErrorBound;
            } else if self.steps >= self.episode_steps {
                self.ending = Ending::Truncated;
            }
        }
        -cost
    }

    /// How the episode stands.
    pub fn ending(&self) -> Ending {
        self.ending
    }

    /// Environment steps taken in this episode.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Environment steps after which the episode is truncated.
    pub fn episode_steps(&self) -> usize {
        self.episode_steps
    }

    /// The plant.
    pub fn plant(&self) -> &OwnedPlant {
        &self.plant
    }

    /// Torques of the last plant step (N·m).
    pub fn tau(&self) -> &Wheels {
        &self.tau
    }

    /// The robot's torque limit (N·m).
    pub fn torque_limit(&self) -> Real {
        self.torque_limit
    }
}

/// What one batch step wrote per robot.
#[derive(Debug, Clone, Copy, Default)]
struct Outcome {
    reward: Real,
    terminated: bool,
    truncated: bool,
}

/// N robots stepped together.
#[derive(Debug)]
pub struct BatchEnv {
    envs: Vec<Env>,
    cfg: EnvConfig,
    threads: Threads,
}

impl BatchEnv {
    /// The robots, on `threads` threads (None: one per core).
    pub fn new(envs: Vec<Env>, cfg: EnvConfig, threads: Option<usize>) -> Result<Self, Error> {
        cfg.validate()?;
        if envs.is_empty() {
            return Err(Error::InvalidParameter {
                name: "num_envs",
                value: 0.0,
                expected: "at least 1 robot",
            });
        }
        Ok(Self {
            envs,
            cfg,
            threads: Threads::new(threads)?,
        })
    }

    /// Robots.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Never: a batch has at least one robot.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// Worker threads.
    pub fn threads(&self) -> usize {
        self.threads.count()
    }

    /// The settings.
    pub fn config(&self) -> &EnvConfig {
        &self.cfg
    }

    /// Robot `i`.
    pub fn env(&self, i: usize) -> Option<&Env> {
        self.envs.get(i)
    }

    fn index(&self, i: usize) -> Result<usize, Error> {
        if i < self.envs.len() {
            Ok(i)
        } else {
            Err(Error::InvalidParameter {
                name: "index",
                value: i as Real,
                expected: "a robot index in [0, num_envs)",
            })
        }
    }

    /// Robot `i` replaced (a new scenario, seed or limit: domain randomisation).
    pub fn replace(&mut self, i: usize, env: Env) -> Result<(), Error> {
        let i = self.index(i)?;
        self.envs[i] = env;
        Ok(())
    }

    /// Robot `i` back to `t = 0`, its noise seeded by `seed`.
    pub fn reset(&mut self, i: usize, seed: u64) -> Result<(), Error> {
        let i = self.index(i)?;
        self.envs[i].reset(seed)
    }

    /// Every observation into `obs` (`N × obs_len`).
    pub fn observations(&self, obs: &mut [f32]) -> Result<(), Error> {
        let w = self.cfg.obs_len();
        check_len("obs", obs.len(), self.envs.len() * w)?;
        for (e, o) in self.envs.iter().zip(obs.chunks_exact_mut(w)) {
            e.write_obs(self.cfg.privileged, o);
        }
        Ok(())
    }

    /// One step of every robot not in `skip` under `actions` (`N × 4`): observations to
    /// `obs` (`N × obs_len`), rewards, terminated and truncated flags to the rest
    /// (`N` each). A skipped robot (one just reset, Gymnasium's next-step autoreset)
    /// writes its observation with reward 0 and both flags false. A robot whose episode
    /// has ended and that is not reset stays as it is and repeats its ending.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        actions: &[Real],
        skip: &[bool],
        obs: &mut [f32],
        reward: &mut [Real],
        terminated: &mut [bool],
        truncated: &mut [bool],
    ) -> Result<(), Error> {
        let n = self.envs.len();
        let w = self.cfg.obs_len();
        check_len("actions", actions.len(), n * 4)?;
        check_len("skip", skip.len(), n)?;
        check_len("obs", obs.len(), n * w)?;
        check_len("reward", reward.len(), n)?;
        check_len("terminated", terminated.len(), n)?;
        check_len("truncated", truncated.len(), n)?;
        let cfg = self.cfg;
        let mut slots: Vec<(&mut Env, Outcome)> = self
            .envs
            .iter_mut()
            .map(|e| (e, Outcome::default()))
            .collect();
        self.threads.for_each(&mut slots, |i, (env, out)| {
            if skip[i] {
                return;
            }
            let reward = if env.ending == Ending::Running {
                env.step(&actions[i * 4..i * 4 + 4], &cfg)
            } else {
                0.0
            };
            *out = Outcome {
                reward,
                terminated: matches!(env.ending, Ending::ErrorBound | Ending::Failed(_)),
                truncated: env.ending == Ending::Truncated,
            };
        });
        // Written after the parallel part, from each robot's own state: the same bits
        // whatever the thread count.
        for (i, ((env, out), o)) in slots.iter().zip(obs.chunks_exact_mut(w)).enumerate() {
            env.write_obs(cfg.privileged, o);
            reward[i] = out.reward;
            terminated[i] = out.terminated;
            truncated[i] = out.truncated;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::Kind;
    use crate::scenario::presets;
    use crate::sim::{run, Scenario};

    fn case2(duration: f64) -> Scenario<'static> {
        Scenario {
            duration,
            ..presets::case2()
        }
    }

    #[test]
    fn zero_residual_is_the_base_closed_loop() {
        // The residual on rise_only with a zero action, one plant step per env step,
        // must be the core's own closed loop (sim::run) bit for bit.
        let scn = case2(0.5);
        let spec = ControllerSpec::new(Kind::RiseOnly);
        let cfg = EnvConfig {
            frame_skip: 1,
            ..EnvConfig::default()
        };
        let owned = OwnedScenario::new(&scn).unwrap();
        let mut env = Env::build(owned, scn.seed, Some(&spec), &cfg, cfg.torque_limit).unwrap();
        let mut c = spec
            .build(scn.reference, &scn.plant.params, scn.dt)
            .unwrap();
        let rec = run(&scn, &mut c, None, true).unwrap().recording.unwrap();
        for k in 0..scn.steps() {
            env.step(&[0.0; 4], &cfg);
            assert_eq!(env.plant().x().as_slice(), &rec.x[6 * (k + 1)..6 * (k + 2)]);
        }
        assert_eq!(env.ending(), Ending::Truncated);
    }

    #[test]
    fn threads_do_not_change_the_bits() {
        let scn = case2(0.2);
        let cfg = EnvConfig {
            frame_skip: 3,
            history: 2,
            privileged: true,
            ..EnvConfig::default()
        };
        let spec = ControllerSpec::new(Kind::RiseOnly);
        let make = |threads| {
            let envs = (0..130)
                .map(|i| {
                    let o = OwnedScenario::new(&scn).unwrap();
                    Env::build(o, i, Some(&spec), &cfg, cfg.torque_limit).unwrap()
                })
                .collect();
            BatchEnv::new(envs, cfg, Some(threads)).unwrap()
        };
        let (mut a, mut b) = (make(1), make(2));
        let n = a.len();
        let w = cfg.obs_len();
        let acts: Vec<Real> = (0..n * 4)
            .map(|j| ((j * 37) % 11) as Real / 5.0 - 1.0)
            .collect();
        let mut outs = [
            (vec![0f32; n * w], vec![0.0; n]),
            (vec![0f32; n * w], vec![0.0; n]),
        ];
        for _ in 0..20 {
            for (batch, (o, r)) in [&mut a, &mut b].into_iter().zip(outs.iter_mut()) {
                let (mut te, mut tr) = (vec![false; n], vec![false; n]);
                batch
                    .step(&acts, &vec![false; n], o, r, &mut te, &mut tr)
                    .unwrap();
            }
            assert_eq!(outs[0], outs[1]);
        }
        assert!(outs[0].1.iter().all(|r| *r < 0.0));
    }

    #[test]
    fn error_bound_terminates_and_bad_settings_are_refused() {
        // Start on the reference, so that only what the action does moves the error.
        let mut scn = case2(5.0);
        let r0 = scn.reference.eval(0.0);
        scn.x0 = State::new(r0.q[0], r0.q[1], r0.q[2], r0.qd[0], r0.qd[1], r0.qd[2]);
        let cfg = EnvConfig {
            error_bound: 0.05,
            ..EnvConfig::default()
        };
        let spec = ControllerSpec::new(Kind::RiseOnly);
        let o = OwnedScenario::new(&scn).unwrap();
        // full torque on every wheel, no base: the robot leaves the path
        let mut env = Env::build(o.clone(), 0, None, &cfg, cfg.torque_limit).unwrap();
        let mut k = 0;
        while env.ending() == Ending::Running {
            env.step(&[1.0, 1.0, 1.0, 1.0], &cfg);
            k += 1;
        }
        assert_eq!(env.ending(), Ending::ErrorBound);
        assert!(k > 1 && k < env.episode_steps(), "{k}");
        // RISE with a zero residual keeps to the path for the whole episode
        let mut env = Env::build(o, 0, Some(&spec), &cfg, cfg.torque_limit).unwrap();
        while env.ending() == Ending::Running {
            env.step(&[0.0; 4], &cfg);
        }
        assert_eq!(env.ending(), Ending::Truncated);
        assert_eq!(env.steps(), env.episode_steps());
        for bad in [
            EnvConfig {
                frame_skip: 0,
                ..cfg
            },
            EnvConfig { history: 0, ..cfg },
            EnvConfig {
                torque_limit: Real::NAN,
                ..cfg
            },
            EnvConfig {
                Q: [-1.0; 6],
                ..cfg
            },
        ] {
            assert!(bad.validate().is_err());
        }
    }
}
