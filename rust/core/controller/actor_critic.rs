//! The online actor–critic of Section 3.3 with a discounted cost, in two modes:
//!
//! * **paper** (`extrapolation = None`, or `n_points = 0`): the Bellman error
//!   (46) at the current error only, the critic law of Kamalapurkar et al. (2015)
//!   (docs/decisions.md, decision 13) and the actor law (47) (decision 14);
//! * **extrapolated** (`n_points > 0`): Bellman-error extrapolation at `N`
//!   points drawn each step, the critic as least squares with forgetting in
//!   information form, the actor following the critic, and an admissibility
//!   guard (docs/learning.md). Only with the crate's `learning` feature (on by
//!   default): without it the mode is refused when the controller is built, and
//!   neither its 21×21 least squares nor nalgebra's Schur decomposition (the
//!   guard) is linked (docs/decisions.md, decision 87).
//!
//! Policy (43) in wheel torques: `û = −½ R⁻¹ Gᵀ ∇ψ(e)ᵀ Ŵa`, `G = [0; M0⁻¹ B(φ)]`.
//! Because `G R⁻¹ Gᵀ = diag(0, 0, 0, s)` for every φ, everything the critic
//! needs (`G û`, `ûᵀRû`, `D1 Ŵa`) is computed in the 3-dim force space.

use crate::math::Real;

use super::nominal::Nominal;
use crate::basis::{grad_psi_t_times, grad_psi_times, psi, Weights, NW};
#[cfg(feature = "learning")]
use crate::basis::{weights_to_P, Mat6};
use crate::dynamics::{State, Vec3, Wheels};
use crate::error::{non_negative, positive, within, Error};
use crate::riccati::ideal_weights;
#[cfg(feature = "learning")]
use crate::rng::Rng;
use nalgebra::SMatrix;

/// 21×21 matrix.
pub type Mat21 = SMatrix<Real, NW, NW>;

crate::named_enum! {
    /// How the critic's continuous law is stepped.
    pub enum CriticStep {
        /// Exact Sherman–Morrison step of the information form (docs/decisions.md,
        /// decision 13): stays positive definite for any step.
        SemiImplicit = "semi_implicit",
        /// Forward Euler, for comparison: diverges once `Δt ηc / ν > 2`.
        ExplicitEuler = "euler",
    }
}

crate::named_enum! {
    /// What the actor–critic learns from while the actuators cut the command
    /// (docs/decisions.md, decision 68).
    pub enum WhenSaturated {
        /// the input the plant was given, `û + Δτ`, in `G u` and `uᵀRu`
        Applied = "applied",
        /// nothing: the critic and the actor hold their weights (the policy still acts)
        Freeze = "freeze",
        /// its own `û`, as if nothing were cut (the paper's law unchanged)
        Commanded = "commanded",
    }
}

/// Actor–critic gains (Table 1 names). Defaults: Table 1, RISE-AC column.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AcGains {
    /// `R = R I4` on wheel torques
    pub R: Real,
    /// diagonal of `Q` on `e` (6)
    pub Q: [Real; 6],
    /// discount γ (1/s)
    pub gamma: Real,
    /// critic rate ηc
    pub eta_c: Real,
    /// actor rate toward the critic ηa1
    pub eta_a1: Real,
    /// actor leakage ηa2
    pub eta_a2: Real,
    /// rate of the `D1` cross term of (47), ηa
    pub eta_a: Real,
    /// critic forgetting β
    pub beta: Real,
    /// normalisation ν of `ρ = 1 + ν ωᵀΓω`
    pub nu: Real,
    /// robust term `λM(z) = kM ‖e‖` (docs/decisions.md, decision 15)
    pub k_M: Real,
    /// initial `Γ = Gamma0 I`
    pub Gamma0: Real,
    /// `Γ` is frozen while `tr(Γ)/21` would exceed this (docs/decisions.md, decision 28)
    pub Gamma_max: Real,
    /// include the `D1` cross term of (47)
    pub cross_term: bool,
    /// discretisation of the critic law
    pub critic_step: CriticStep,
    /// what the laws learn from while the actuators cut the command (not in the paper)
    pub when_saturated: WhenSaturated,
}

crate::fields!(AcGains, "AcGains" {
    "R" => R,
    "Q" => Q,
    "gamma" => gamma,
    "eta_c" => eta_c,
    "eta_a1" => eta_a1,
    "eta_a2" => eta_a2,
    "eta_a" => eta_a,
    "beta" => beta,
    "nu" => nu,
    "k_M" => k_M,
    "Gamma0" => Gamma0,
    "Gamma_max" => Gamma_max,
    "cross_term" => cross_term,
    "critic_step" => critic_step,
    "when_saturated" => when_saturated,
});

impl Default for AcGains {
    fn default() -> Self {
        Self::table1_rise_ac()
    }
}

impl AcGains {
    /// The gains Table 1 of the paper lists for an actor–critic.
    pub const TABLE1_KEYS: &'static [&'static str] = &[
        "R", "Q", "gamma", "eta_c", "eta_a1", "eta_a2", "beta", "nu", "eta_a",
    ];
    /// The gains the ideal weights `W*` depend on (all a fixed-`W*` policy takes).
    pub const RICCATI_KEYS: &'static [&'static str] = &["R", "Q", "gamma", "k_M"];

    /// Table 1, RISE-AC RL (ηa = ηc, docs/decisions.md, decision 14).
    pub fn table1_rise_ac() -> Self {
        Self {
            R: 1.0,
            Q: [10.0; 6],
            gamma: 0.5,
            eta_c: 0.08,
            eta_a1: 0.2,
            eta_a2: 50.0,
            eta_a: 0.08,
            beta: 1e-3,
            nu: 1e-3,
            k_M: 1.0,
            // Not in the paper. With Γ0 = I the D1 term of (47) blows up within 0.6 s
            // (ρ = 1 + ν ωᵀΓω is too small to normalise it); 10 I is the smallest decade
            // at which the law as printed runs both cases (docs/decisions.md, decision 27).
            Gamma0: 10.0,
            Gamma_max: 1e3,
            cross_term: true,
            critic_step: CriticStep::SemiImplicit,
            // The paper mode amplifies any perturbation (decision 23): learning from the
            // cut input blows it up within 0.4 s at 5 N·m, so it holds its weights (decision 68).
            when_saturated: WhenSaturated::Freeze,
        }
    }

    /// Table 1, Robust-based RL.
    pub fn table1_robust_rl() -> Self {
        Self {
            gamma: 1e-3,
            eta_c: 2.3,
            eta_a1: 8.0,
            eta_a2: 1e-3,
            eta_a: 1e-3,
            ..Self::table1_rise_ac()
        }
    }

    /// Range checks.
    pub fn validate(&self) -> Result<(), Error> {
        positive("R", self.R)?;
        for q in self.Q.iter() {
            non_negative("Q", *q)?;
        }
        positive("gamma", self.gamma)?;
        non_negative("eta_c", self.eta_c)?;
        non_negative("eta_a1", self.eta_a1)?;
        non_negative("eta_a2", self.eta_a2)?;
        non_negative("eta_a", self.eta_a)?;
        non_negative("beta", self.beta)?;
        non_negative("nu", self.nu)?;
        non_negative("k_M", self.k_M)?;
        positive("Gamma0", self.Gamma0)?;
        positive("Gamma_max", self.Gamma_max)?;
        Ok(())
    }
}

/// Settings of the extrapolated (learning) mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extrapolation {
    /// points drawn each step, N
    pub n_points: usize,
    /// half-width of the box for position errors (m, rad)
    pub box_pos: Real,
    /// half-width of the box for velocity errors (m/s, rad/s)
    pub box_vel: Real,
    /// draw around the current error instead of around zero
    pub around_current: bool,
    /// weight of the current point ηc1
    pub eta_c1: Real,
    /// weight of the extrapolated points ηc2
    pub eta_c2: Real,
    /// forgetting rate βΓ of the information matrix Λ (1/s)
    pub forgetting: Real,
    /// prior `Λ0 = prior I`
    pub prior: Real,
    /// normalisation `ρi = 1 + ν ωiᵀωi`
    pub nu: Real,
    /// refuse actor updates whose policy is not admissible
    pub guard: bool,
    /// the guard admits a policy when every eigenvalue of the sampled closed loop has
    /// modulus below `exp(−guard_margin Δt)` (≈ continuous eigenvalues with real part
    /// below `−guard_margin`; 0: strictly stabilising; `−γ/2`: the discounted-cost test
    /// of docs/learning.md, which admits slow growth)
    pub guard_margin: Real,
    /// after a refusal, jump to the critic's policy if the critic's relative Bellman
    /// residual `Σδi²/Σci²` at the points is below this and that policy is admissible
    pub escape_tol: Real,
    /// seed of the point generator
    pub seed: u64,
}

crate::fields!(Extrapolation, "Extrapolation" {
    "n_points" => n_points [max 10000],
    "box_pos" => box_pos,
    "box_vel" => box_vel,
    "around_current" => around_current,
    "eta_c1" => eta_c1,
    "eta_c2" => eta_c2,
    "forgetting" => forgetting,
    "prior" => prior,
    "nu_ls" => nu,
    "guard" => guard,
    "guard_margin" => guard_margin,
    "escape_tol" => escape_tol,
});

impl Default for Extrapolation {
    fn default() -> Self {
        Self {
            n_points: 21,
            box_pos: 0.5,
            box_vel: 0.5,
            around_current: false,
            eta_c1: 1.0,
            eta_c2: 1.0,
            forgetting: 15.0,
            prior: 1e-6,
            // Normalising ρi = 1 + ‖ωi‖² keeps the large errors of the transient from
            // dominating the least squares (convergence to 1 % in ≤ 1.7 s vs ≤ 2.9 s with ν = 0).
            nu: 1.0,
            guard: true,
            guard_margin: 0.0,
            escape_tol: 1e-6,
            seed: 0,
        }
    }
}

impl Extrapolation {
    /// Range checks.
    pub fn validate(&self) -> Result<(), Error> {
        within(
            "n_points",
            self.n_points as Real,
            0.0,
            10_000.0,
            "an integer in [0, 10000]",
        )?;
        positive("box_pos", self.box_pos)?;
        positive("box_vel", self.box_vel)?;
        non_negative("eta_c1", self.eta_c1)?;
        non_negative("eta_c2", self.eta_c2)?;
        non_negative("forgetting", self.forgetting)?;
        positive("prior", self.prior)?;
        non_negative("nu_ls", self.nu)?;
        crate::error::finite("guard_margin", self.guard_margin)?;
        non_negative("escape_tol", self.escape_tol)?;
        Ok(())
    }
}

/// What one update produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AcOutput {
    /// wheel torques `û` (N·m)
    pub u: Wheels,
    /// `B û` (generalised force)
    pub F: Vec3,
    /// Bellman error at the current error, before the update
    pub bellman: Real,
    /// the guard refused the actor update
    pub rejected: bool,
}

/// Actor–critic state. Heap-free; about 8 kB.
#[derive(Debug, Clone, PartialEq)]
pub struct ActorCritic {
    /// gains
    pub gains: AcGains,
    /// learning mode, if any
    pub extrapolation: Option<Extrapolation>,
    nominal: Nominal,
    dt: Real,
    W_star: Weights,
    Wc0: Weights,
    Wa0: Weights,
    /// critic weights Ŵc
    pub Wc: Weights,
    /// actor weights Ŵa
    pub Wa: Weights,
    Gamma: Mat21,
    /// `f32` only: the critic gain is `(1 + Gamma_excess) Γ`; the paper mode's
    /// forgetting factor `1/(1 − Δt ηc β) = 1 + 8·10⁻⁸` is below half an `f32` ulp,
    /// so it is gathered here and folded into `Γ` once it is large (decision 92).
    #[cfg(feature = "f32")]
    Gamma_excess: Real,
    #[cfg(feature = "learning")]
    Lambda: Mat21,
    #[cfg(feature = "learning")]
    rng: Rng,
    /// The guard's Lyapunov certificate `X` of the last policy its Schur test admitted
    /// (decision 93): a candidate `Φ` with `b² X − ΦᵀXΦ ≻ 0` is admitted without a
    /// decomposition. In checkpoints, so a resumed run decomposes when the original did.
    #[cfg(feature = "learning")]
    certificate: Option<Mat6>,
    /// actor updates the guard refused so far
    pub rejections: u64,
}

/// Bellman pieces at one error `e` for the policy of `Wa`.
struct Bellman {
    /// velocity rows of `∇ψ(e)ᵀ Ŵa`, which the policy and the D1 term reuse
    gv: Vec3,
    omega: Weights,
    cost: Real,
}

impl ActorCritic {
    /// New actor–critic with initial weights `Wc0`, `Wa0` (use [`ActorCritic::ideal`] for `W*`).
    pub fn new(
        gains: AcGains,
        extrapolation: Option<Extrapolation>,
        nominal: Nominal,
        dt: Real,
        Wc0: Weights,
        Wa0: Weights,
    ) -> Result<Self, Error> {
        gains.validate()?;
        if let Some(x) = &extrapolation {
            x.validate()?;
        }
        positive("dt", dt)?;
        // The discrete steps scale Λ (or Γ⁻¹) by 1 − Δt·rate: it must stay positive.
        if dt * gains.eta_c * gains.beta >= 1.0 {
            return Err(Error::InvalidParameter {
                name: "beta",
                value: gains.beta,
                expected: "such that dt·eta_c·beta < 1",
            });
        }
        #[cfg(not(feature = "learning"))]
        if extrapolation.is_some_and(|x| x.n_points > 0) {
            return Err(Error::NotApplicable {
                name: "learning='extrapolated'",
                applies: "fmwr-core built with its `learning` feature",
            });
        }
        if let Some(x) = &extrapolation {
            if dt * x.forgetting >= 1.0 {
                return Err(Error::InvalidParameter {
                    name: "forgetting",
                    value: x.forgetting,
                    expected: "< 1/dt (1/s)",
                });
            }
        }
        let W_star = Self::checked_ideal(&gains, &nominal)?;
        for w in Wc0.iter().chain(Wa0.iter()) {
            crate::error::finite("initial weights", *w)?;
        }
        Ok(Self {
            gains,
            extrapolation,
            nominal,
            dt,
            W_star,
            Wc0,
            Wa0,
            Wc: Wc0,
            Wa: Wa0,
            Gamma: Mat21::identity() * gains.Gamma0,
            #[cfg(feature = "f32")]
            Gamma_excess: 0.0,
            #[cfg(feature = "learning")]
            Lambda: Mat21::identity() * extrapolation.map(|x| x.prior).unwrap_or(1.0),
            #[cfg(feature = "learning")]
            rng: Rng::new(extrapolation.map(|x| x.seed).unwrap_or(0)),
            #[cfg(feature = "learning")]
            certificate: None,
            rejections: 0,
        })
    }

    /// `W*` for these gains and this nominal model.
    pub fn ideal(gains: &AcGains, nominal: &Nominal) -> Weights {
        let s = [nominal.s[0], nominal.s[1], nominal.s[2]];
        ideal_weights(&gains.Q, gains.k_M, &s, gains.gamma)
    }

    /// [`ActorCritic::ideal`], refusing gains that make it non-finite.
    pub fn checked_ideal(gains: &AcGains, nominal: &Nominal) -> Result<Weights, Error> {
        let W = Self::ideal(gains, nominal);
        if W.iter().all(|w| w.is_finite()) {
            return Ok(W);
        }
        // Blame the robot when the same gains give finite weights for the paper's robot
        // (an inertia of 1e300 makes G R⁻¹ Gᵀ vanish), else the gains.
        let paper = Nominal::new(&crate::RobotParams::default(), nominal.R)?;
        if Self::ideal(gains, &paper).iter().all(|w| w.is_finite()) {
            Err(Error::InvalidParameter {
                name: "params",
                value: nominal.s.min(),
                expected:
                    "robot parameters (mb, mw, Ib, Iw, r, a, b) for which the ideal weights W* are \
                           finite: s = diag(M0⁻¹ B R⁻¹ Bᵀ M0⁻¹) is too small or too large",
            })
        } else {
            Err(Error::InvalidParameter {
                name: "gamma",
                value: gains.gamma,
                expected: "such that the ideal weights W* are finite (check Q, R and k_M too)",
            })
        }
    }

    /// The ideal weights `W*`.
    pub fn W_star(&self) -> &Weights {
        &self.W_star
    }

    /// Current critic gain Γ (paper mode; in `f32` up to the gathered forgetting
    /// factor, at most 1 + 2⁻¹⁰, which [`ActorCritic::Gamma_scale`] gives).
    pub fn Gamma(&self) -> &Mat21 {
        &self.Gamma
    }

    /// The factor the stored `Γ` is to be multiplied by (1 in the `f64` build).
    pub fn Gamma_scale(&self) -> Real {
        #[cfg(feature = "f32")]
        {
            1.0 + self.Gamma_excess
        }
        #[cfg(not(feature = "f32"))]
        {
            1.0
        }
    }

    /// Back to the initial weights and gains.
    pub fn reset(&mut self) {
        self.Wc = self.Wc0;
        self.Wa = self.Wa0;
        self.Gamma = Mat21::identity() * self.gains.Gamma0;
        #[cfg(feature = "f32")]
        {
            self.Gamma_excess = 0.0;
        }
        #[cfg(feature = "learning")]
        {
            self.Lambda = Mat21::identity() * self.extrapolation.map(|x| x.prior).unwrap_or(1.0);
            self.rng = Rng::new(self.extrapolation.map(|x| x.seed).unwrap_or(0));
            self.certificate = None;
        }
        self.rejections = 0;
    }

    /// Velocity rows of `∇ψ(e)ᵀ W` (a generalised-momentum-like 3-vector).
    #[inline]
    fn grad_v(e: &State, W: &Weights) -> Vec3 {
        let g = grad_psi_t_times(e, W);
        Vec3::new(g[3], g[4], g[5])
    }

    /// `G û` as a 6-vector for the policy of `W` at `e`: `[0; −½ s ∘ (∇ψᵀW)_v]`.
    #[inline]
    fn G_u(&self, gv: &Vec3) -> State {
        let a = -0.5 * self.nominal.s.component_mul(gv);
        State::new(0.0, 0.0, 0.0, a[0], a[1], a[2])
    }

    /// `ω = ∇ψ(e)(A e + G û) − γ ψ(e)` and the instantaneous cost
    /// `eᵀQe + λM² + ûᵀRû` for the policy of `Wa`.
    #[inline]
    fn bellman_at(&self, e: &State, Wa: &Weights) -> Bellman {
        let gs = &self.gains;
        let gv = Self::grad_v(e, Wa);
        let Gu = self.G_u(&gv);
        let edot = State::new(e[3], e[4], e[5], Gu[3], Gu[4], Gu[5]);
        let omega = grad_psi_times(e, &edot) - psi(e) * gs.gamma;
        let mut cost = 0.0;
        for i in 0..6 {
            cost += (gs.Q[i] + gs.k_M * gs.k_M) * e[i] * e[i];
        }
        // ûᵀRû = ¼ (∇ψᵀWa)ᵀ G R⁻¹ Gᵀ (∇ψᵀWa)
        cost += 0.25 * gv.component_mul(&gv).dot(&self.nominal.s);
        Bellman { gv, omega, cost }
    }

    /// `û` in wheel torques and `B û`, for `Wa` at error `e` and heading `φ`.
    #[inline]
    pub fn policy(&self, e: &State, phi: Real) -> (Wheels, Vec3) {
        self.nominal.policy(e, phi, &self.Wa)
    }

    /// One step: policy at the current weights, then the critic and actor updates.
    pub fn step(&mut self, e: &State, phi: Real) -> AcOutput {
        self.step_with_cut(e, phi, None)
    }

    /// [`ActorCritic::step`] when the actuators cut the last command by `Δτ` (wheel
    /// torques; `cut = (Δτ, B(φ)Δτ)`): the Bellman error at the current error uses the
    /// input the plant was given, `û + Δτ`, in `G u` and `uᵀRu` (decision 68).
    pub fn step_with_cut(
        &mut self,
        e: &State,
        phi: Real,
        cut: Option<&(Wheels, Vec3)>,
    ) -> AcOutput {
        // ∇ψ(e)ᵀŴa once: for the policy, the Bellman error and the D1 term.
        let mut here = self.bellman_at(e, &self.Wa);
        let (u, F) = self.nominal.policy_from_grad(&here.gv, phi);
        let mut freeze = false;
        if let Some((du, dF)) = cut {
            match self.gains.when_saturated {
                WhenSaturated::Applied => {
                    let a = dF.component_div(&self.nominal.m);
                    let Gdu = State::new(0.0, 0.0, 0.0, a[0], a[1], a[2]);
                    here.omega += grad_psi_times(e, &Gdu);
                    here.cost += self.gains.R * (2.0 * u.dot(du) + du.dot(du));
                }
                WhenSaturated::Freeze => freeze = true,
                WhenSaturated::Commanded => {}
            }
        }
        let bellman = here.cost + self.Wc.dot(&here.omega);
        if freeze {
            return AcOutput {
                u,
                F,
                bellman,
                rejected: false,
            };
        }
        let rejected = match self.extrapolation {
            // Without `learning`, `new` refuses n_points > 0: the paper's laws are all there is.
            #[cfg(feature = "learning")]
            Some(x) if x.n_points > 0 => self.update_extrapolated(e, &here, &x),
            _ => {
                self.update_paper(e, &here, bellman);
                false
            }
        };
        AcOutput {
            u,
            F,
            bellman,
            rejected,
        }
    }

    /// Paper mode: Kamalapurkar et al. (2015) critic, actor (47).
    #[cfg(not(feature = "f32"))]
    fn update_paper(&mut self, e: &State, here: &Bellman, delta: Real) {
        let gs = self.gains;
        let kappa = self.dt * gs.eta_c;
        let omega = &here.omega;
        // Γ stays symmetric (to rounding): its updates are outer products of one vector.
        // By reference: `self.Gamma * ω` would copy the 21×21 Γ onto the stack first
        // (clippy's op_ref prefers that copy for a `Copy` type).
        #[allow(clippy::op_ref)]
        let Gw = &self.Gamma * omega;
        let s = omega.dot(&Gw);
        let rho = 1.0 + gs.nu * s;
        if kappa > 0.0 {
            // Γ⁺ = α ΓωωᵀΓ + σ Γ in one in-place pass; its trace is known beforehand,
            // so freezing needs no trial copy.
            let (alpha, sigma) = match gs.critic_step {
                CriticStep::SemiImplicit => {
                    self.Wc -= Gw * (kappa * delta / (rho + kappa * s));
                    let f = 1.0 - kappa * gs.beta;
                    (-kappa / ((f * rho + kappa * s) * f), 1.0 / f)
                }
                CriticStep::ExplicitEuler => {
                    self.Wc -= Gw * (kappa * delta / rho);
                    (-kappa / rho, 1.0 + kappa * gs.beta)
                }
            };
            let new_trace = alpha * Gw.norm_squared() + sigma * self.Gamma.trace();
            // Freeze Γ rather than let forgetting blow it up without excitation.
            if new_trace <= gs.Gamma_max * NW as Real {
                self.Gamma.ger(alpha, &Gw, &Gw, sigma);
            }
        }
        self.Wa = self.actor_step(e, here, rho);
    }

    /// Paper mode in `f32`: the law of the `f64` build with `Γ = c G`,
    /// `c = 1 + Gamma_excess`. `Γ⁺ = σ Γ + α Γωωᵀ Γ` becomes `c⁺ = σ c` (the excess
    /// `σ − 1` added exactly, not multiplied in as a rounded factor) and
    /// `G⁺ = G + (α c / σ) GωωᵀG`; `G` absorbs `c` once the excess passes 2⁻¹⁰,
    /// a rounding of 6·10⁻⁸ every ~10⁴ steps instead of a 25 % error in every one.
    #[cfg(feature = "f32")]
    fn update_paper(&mut self, e: &State, here: &Bellman, delta: Real) {
        let gs = self.gains;
        let kappa = self.dt * gs.eta_c;
        let omega = &here.omega;
        let c = 1.0 + self.Gamma_excess;
        #[allow(clippy::op_ref)] // by reference: no 21×21 copy on the stack
        let g = &self.Gamma * omega;
        let Gw = g * c;
        let s = omega.dot(&Gw);
        let rho = 1.0 + gs.nu * s;
        if kappa > 0.0 {
            let kb = kappa * gs.beta;
            // (α, σ − 1) of the f64 law, σ − 1 formed without the rounded 1 − κβ.
            let (alpha, excess) = match gs.critic_step {
                CriticStep::SemiImplicit => {
                    self.Wc -= Gw * (kappa * delta / (rho + kappa * s));
                    let f = 1.0 - kb;
                    (-kappa / ((f * rho + kappa * s) * f), kb / f)
                }
                CriticStep::ExplicitEuler => {
                    self.Wc -= Gw * (kappa * delta / rho);
                    (-kappa / rho, kb)
                }
            };
            let c_next_excess = self.Gamma_excess + excess + self.Gamma_excess * excess;
            let a = alpha * c / (1.0 + excess);
            let new_trace = (1.0 + c_next_excess) * (a * g.norm_squared() + self.Gamma.trace());
            if new_trace <= gs.Gamma_max * NW as Real {
                self.Gamma.ger(a, &g, &g, 1.0);
                self.Gamma_excess = c_next_excess;
                if self.Gamma_excess > 1.0 / 1024.0 {
                    self.Gamma *= 1.0 + self.Gamma_excess;
                    self.Gamma_excess = 0.0;
                }
            }
        }
        self.Wa = self.actor_step(e, here, rho);
    }

    /// Actor (47) toward the current critic, semi-implicit in its linear part so any
    /// `ηa1 + ηa2` is stable: `(Ŵa + Δt (ηa1 Ŵc + (ηa/4) D1 Ŵa ωᵀŴc/ρ)) / (1 + Δt (ηa1 + ηa2))`.
    #[inline]
    fn actor_step(&self, e: &State, here: &Bellman, rho: Real) -> Weights {
        let gs = &self.gains;
        let h = self.dt;
        let mut drive = self.Wc * gs.eta_a1;
        if gs.cross_term && gs.eta_a > 0.0 {
            let Gs = self.G_u(&here.gv) * -2.0; // [0; s ∘ gv]
            let D1_Wa = grad_psi_times(e, &Gs);
            drive += D1_Wa * (0.25 * gs.eta_a * here.omega.dot(&self.Wc) / rho);
        }
        (self.Wa + drive * h) / (1.0 + h * (gs.eta_a1 + gs.eta_a2))
    }

    /// Learning mode: least-squares critic with extrapolation, actor toward the critic, guard.
    // Out of line: inlined, its 21×21 temporaries (Φ, Λ + hΦ, the Cholesky factor)
    // were in the frame of every `step`, the paper mode's too (17 kB of stack on a
    // Cortex-M4 instead of ~1.6 kB: docs/firmware.md).
    #[cfg(feature = "learning")]
    #[inline(never)]
    fn update_extrapolated(&mut self, e: &State, here: &Bellman, x: &Extrapolation) -> bool {
        let h = self.dt;
        let mut Phi = Mat21::zeros();
        let mut b = Weights::zeros();
        let rho0 = 1.0 + x.nu * here.omega.norm_squared();
        Phi.ger(x.eta_c1 / rho0, &here.omega, &here.omega, 1.0);
        b += here.omega * (x.eta_c1 * here.cost / rho0);
        let w = x.eta_c2 / x.n_points as Real;
        // Relative Bellman residual of the critic at the points, for the guard's escape.
        let (mut res_num, mut res_den) = (0.0, 0.0);
        for _ in 0..x.n_points {
            let mut ei = State::zeros();
            for k in 0..6 {
                let half = if k < 3 { x.box_pos } else { x.box_vel };
                let centre = if x.around_current { e[k] } else { 0.0 };
                ei[k] = centre + self.rng.uniform_in(-half, half);
            }
            let bi = self.bellman_at(&ei, &self.Wa);
            let di = bi.cost + self.Wc.dot(&bi.omega);
            res_num += di * di;
            res_den += bi.cost * bi.cost;
            let rho = 1.0 + x.nu * bi.omega.norm_squared();
            Phi.ger(w / rho, &bi.omega, &bi.omega, 1.0);
            b += bi.omega * (w * bi.cost / rho);
        }
        // Backward Euler: (Λ + hΦ) ΔW = −h (Φ Ŵc + b).
        // The 21×21 matrices by reference and updated in place (same arithmetic, element
        // by element): each by-value `Φ` or `Λ` would be another 3.5 kB stack copy.
        #[allow(clippy::op_ref)] // by reference on purpose: see above
        let rhs = (&Phi * &self.Wc + b) * h;
        let mut Lambda_h = self.Lambda;
        Lambda_h.zip_apply(&Phi, |l, p| *l += p * h);
        if let Some(chol) = Lambda_h.cholesky() {
            self.Wc -= chol.solve(&rhs);
        }
        let keep = 1.0 - h * x.forgetting;
        self.Lambda.zip_apply(&Phi, |l, p| *l = *l * keep + p * h);
        // Actor follows the critic (no Γ here: the D1 term, if on, is normalised by ‖ω‖²).
        let rho = 1.0 + self.gains.nu * here.omega.norm_squared();
        let candidate = self.actor_step(e, here, rho);
        if !x.guard || self.admissible_certified(&candidate) {
            self.Wa = candidate;
            return false;
        }
        self.rejections += 1;
        // Refused. From a policy near the stability boundary even a small step toward
        // a good critic can leave the stable set, and the actor would stay trapped.
        // Once the critic has converged for the current policy (tiny Bellman residual
        // at the points), its own policy is a policy-iteration step (Kleinman): take it
        // if it is admissible.
        let Wc = self.Wc;
        if res_num <= x.escape_tol * res_den && self.admissible_certified(&Wc) {
            self.Wa = self.Wc;
        }
        true
    }

    /// The closed loop `A − D P(Wa)` of the policy of `Wa` on the nominal error
    /// dynamics (`G û = −G R⁻¹ Gᵀ P e = −D P e`). Feature `learning`.
    #[cfg(feature = "learning")]
    pub fn closed_loop(&self, Wa: &Weights) -> Mat6 {
        let P = weights_to_P(Wa);
        let mut Acl = Mat6::zeros();
        for i in 0..3 {
            Acl[(i, i + 3)] = 1.0;
            for j in 0..6 {
                Acl[(i + 3, j)] = -self.nominal.s[i] * P[(i + 3, j)];
            }
        }
        Acl
    }

    /// Is the policy of `Wa` admissible: does it stabilise the nominal error dynamics
    /// *as sampled by the controller*? With a zero-order hold over Δt and `A² = 0`,
    /// `e_{k+1} = [I + Δt A − (Δt I + Δt²/2 A) D P(Wa)] e_k`; every eigenvalue must have
    /// modulus below `exp(−guard_margin Δt)`. (As Δt → 0 this is `A − D P` Hurwitz; at
    /// Δt > 0 it also refuses gains too high for the loop rate.) Feature `learning`
    /// (nalgebra's Schur decomposition).
    #[cfg(feature = "learning")]
    pub fn admissible(&self, Wa: &Weights) -> bool {
        let (Phi, bound) = self.sampled_closed_loop(Wa);
        Self::schur_admits(Phi, bound)
    }

    /// `Φ` of [`ActorCritic::admissible`] for the policy of `Wa`, and the bound
    /// `exp(−guard_margin Δt)` its eigenvalues' moduli must stay below.
    #[cfg(feature = "learning")]
    fn sampled_closed_loop(&self, Wa: &Weights) -> (Mat6, Real) {
        let margin = self.extrapolation.map(|x| x.guard_margin).unwrap_or(0.0);
        let h = self.dt;
        let mut A = Mat6::zeros();
        for i in 0..3 {
            A[(i, i + 3)] = 1.0;
        }
        let DP = A - self.closed_loop(Wa); // = D P(Wa), lower rows only
        let Phi = Mat6::identity() + A * h - (Mat6::identity() * h + A * (0.5 * h * h)) * DP;
        (Phi, crate::math::exp(-margin * h))
    }

    /// Every eigenvalue of `Phi` (nalgebra's Schur decomposition) of modulus below `bound`.
    #[cfg(feature = "learning")]
    fn schur_admits(Phi: Mat6, bound: Real) -> bool {
        // Convergence of the QR sweeps relative to the diagonal: 1e-14 in f64; an f32
        // subdiagonal never gets below its epsilon, so asking for more fails every time.
        let tol: Real = if crate::math::SINGLE_PRECISION {
            Real::EPSILON
        } else {
            1e-14
        };
        match nalgebra::linalg::Schur::try_new(Phi, tol, 500) {
            Some(schur) => schur
                .complex_eigenvalues()
                .iter()
                .all(|l| l.re * l.re + l.im * l.im < bound * bound),
            None => false,
        }
    }

    /// The guard of the learning mode: [`ActorCritic::admissible`] without a Schur
    /// decomposition while the certificate of the last admitted policy covers the
    /// candidate (decision 93). A certificate `X ≻ 0` with `b² X − ΦᵀXΦ ≻ 0` proves
    /// every eigenvalue of `Φ` below `b` in modulus (Lyapunov), so the certified answer
    /// is the decomposition's; only a refusal by the certificate costs a decomposition.
    #[cfg(feature = "learning")]
    fn admissible_certified(&mut self, Wa: &Weights) -> bool {
        let (Phi, bound) = self.sampled_closed_loop(Wa);
        if let Some(X) = &self.certificate {
            if Self::certifies(X, &Phi, bound) {
                return true;
            }
        }
        let admitted = Self::schur_admits(Phi, bound);
        if admitted {
            self.certificate = Self::lyapunov_certificate(&(Phi / bound));
        }
        admitted
    }

    /// `b² X − ΦᵀXΦ` positive definite (its Cholesky factorisation exists).
    #[cfg(feature = "learning")]
    fn certifies(X: &Mat6, Phi: &Mat6, bound: Real) -> bool {
        let M = X * (bound * bound) - Phi.transpose() * X * Phi;
        M.cholesky().is_some()
    }

    /// `X = Σₖ (Aᵀ)ᵏ Aᵏ`, the solution of `X − AᵀXA = I` for a Schur-stable `A`, by
    /// doubling (Smith): `X ← X + Aᵀ X A`, `A ← A²` until `A` has vanished. None if it
    /// does not vanish within 2⁴⁰ steps' worth (a spectral radius too close to 1).
    #[cfg(feature = "learning")]
    fn lyapunov_certificate(A: &Mat6) -> Option<Mat6> {
        let mut X = Mat6::identity();
        let mut Ak = *A;
        for _ in 0..40 {
            X += Ak.transpose() * X * Ak;
            Ak = Ak * Ak;
            let size = Ak.amax();
            if !size.is_finite() || !X.iter().all(|x| x.is_finite()) {
                return None;
            }
            if size < Real::EPSILON {
                return Some(X);
            }
        }
        None
    }
}

#[cfg(feature = "std")]
impl crate::checkpoint::Checkpoint for ActorCritic {
    fn save(&self, w: &mut crate::checkpoint::Writer) {
        w.tag("actor_critic");
        w.f64s(self.Wc.as_slice());
        w.f64s(self.Wa.as_slice());
        w.f64s(self.Gamma.as_slice());
        #[cfg(feature = "f32")]
        w.f64s(&[self.Gamma_excess]);
        w.f64s(self.Lambda.as_slice());
        w.u64(u64::from(self.certificate.is_some()));
        w.f64s(self.certificate.unwrap_or_default().as_slice());
        crate::checkpoint::Checkpoint::save(&self.rng, w);
        w.u64(self.rejections);
    }
    fn load(&mut self, r: &mut crate::checkpoint::Reader<'_>) -> Result<(), Error> {
        r.tag("actor_critic")?;
        r.f64s(self.Wc.as_mut_slice())?;
        r.f64s(self.Wa.as_mut_slice())?;
        r.f64s(self.Gamma.as_mut_slice())?;
        #[cfg(feature = "f32")]
        r.f64s(core::slice::from_mut(&mut self.Gamma_excess))?;
        r.f64s(self.Lambda.as_mut_slice())?;
        let certified = r.u64()?;
        let mut X = Mat6::zeros();
        r.f64s(X.as_mut_slice())?;
        self.certificate = match certified {
            0 => None,
            1 => Some(X),
            _ => return r.tag("a certificate flag"),
        };
        crate::checkpoint::Checkpoint::load(&mut self.rng, r)?;
        self.rejections = r.u64()?;
        Ok(())
    }
}

#[cfg(all(test, feature = "learning"))]
mod tests {
    use super::*;
    use crate::RobotParams;

    fn learner() -> ActorCritic {
        let gains = AcGains::default();
        let nominal = Nominal::new(&RobotParams::default(), gains.R).unwrap();
        let W = ActorCritic::ideal(&gains, &nominal);
        ActorCritic::new(gains, Some(Extrapolation::default()), nominal, 1e-3, W, W).unwrap()
    }

    /// The certificate of an admitted policy admits only what the Schur test admits,
    /// admits its own policy and policies near it, and does not cover far ones.
    #[test]
    fn certificate_agrees_with_the_decomposition() {
        let mut ac = learner();
        let W = *ac.W_star();
        let (Phi, b) = ac.sampled_closed_loop(&W);
        let X = ActorCritic::lyapunov_certificate(&(Phi / b)).expect("W* is stabilising");
        assert!(ActorCritic::certifies(&X, &Phi, b));
        let mut rng = Rng::new(7);
        let (mut certified, mut refused_by_schur) = (0, 0);
        for k in 0..400 {
            // perturbations from 1e-4 to ~10 (relative), some destabilising
            let scale = 1e-4 * (10.0 as Real).powf(k as Real / 80.0);
            let Wp = W.map(|w| {
                w * (1.0 + scale * rng.uniform_in(-1.0, 1.0)) + scale * rng.uniform_in(-1.0, 1.0)
            });
            let (Phi_p, _) = ac.sampled_closed_loop(&Wp);
            let schur = ActorCritic::schur_admits(Phi_p, b);
            if ActorCritic::certifies(&X, &Phi_p, b) {
                certified += 1;
                assert!(
                    schur,
                    "certified a policy the decomposition refuses (scale {scale:e})"
                );
            }
            if !schur {
                refused_by_schur += 1;
            }
            // the cached guard gives the decomposition's answer
            assert_eq!(ac.admissible_certified(&Wp), schur);
        }
        assert!(
            certified > 50,
            "the certificate covered only {certified} of 400"
        );
        assert!(
            refused_by_schur > 0,
            "no perturbation was large enough to destabilise"
        );
    }
}
