//! Feed-forward + optional RISE + an RL policy (learning, fixed or none): the
//! shape shared by `rise_ac`, `robust_rl`, `ac_only`, `rise_only`, `rise_lqr`, `lqr`.
//!
//! Per step (docs/algorithm.md): reference (15) → errors → `τr` (17) → RISE (19)
//! → policy (43) → Bellman error (46) and updates → `τ = B⁺(τr + χ) + û` (44).
//!
//! The RL part is a type parameter (docs/decisions.md, decision 95): [`Policy`],
//! chosen at run time, for everything the catalogue builds, or [`NoPolicy`] for a
//! RISE-only controller whose type holds no actor–critic, so a firmware that builds
//! one with [`ControllerSpec::build_rise_only`](super::ControllerSpec::build_rise_only)
//! links none.

use crate::math::Real;

use super::{saturate, ActorCritic, Controller, Nominal, Rise, StepInfo};
use crate::basis::Weights;
use crate::dynamics::{allocate, generalised_force, State, Vec3, Wheels};
use crate::error::{positive, Error};
use crate::reference::{RefSample, Reference};

/// The RL part of a [`Tracker`].
#[derive(Debug, Clone, PartialEq)]
pub enum Policy {
    /// none
    None,
    /// fixed weights (e.g. `W*`): `û = −½ R⁻¹ Gᵀ ∇ψᵀ W`; `(W, W)` are reported as (Ŵc, Ŵa)
    Fixed(Weights, Weights),
    /// the online actor–critic
    Learning(ActorCritic),
}

/// What the RL part of a [`Tracker`] does in one step.
pub trait PolicyLaw {
    /// `(û, B û, δ, guard refused)` at error `e` and heading `phi`; `cut` is the
    /// actuators' cut of the last command, `(Δτ, B(φ)Δτ)`, when a limit acted.
    fn act(
        &mut self,
        n: &Nominal,
        e: &State,
        phi: Real,
        cut: Option<&(Wheels, Vec3)>,
    ) -> (Wheels, Vec3, Real, bool);

    /// `(Ŵc, Ŵa)` where it holds weights.
    fn weights(&self) -> Option<(&Weights, &Weights)>;

    /// Back to the initial internal state.
    fn reset(&mut self);
}

impl PolicyLaw for Policy {
    #[inline]
    fn act(
        &mut self,
        n: &Nominal,
        e: &State,
        phi: Real,
        cut: Option<&(Wheels, Vec3)>,
    ) -> (Wheels, Vec3, Real, bool) {
        match self {
            Policy::None => NoPolicy.act(n, e, phi, cut),
            Policy::Fixed(_, Wa) => {
                let (u, F) = n.policy(e, phi, Wa);
                (u, F, 0.0, false)
            }
            Policy::Learning(ac) => {
                let o = ac.step_with_cut(e, phi, cut);
                (o.u, o.F, o.bellman, o.rejected)
            }
        }
    }

    fn weights(&self) -> Option<(&Weights, &Weights)> {
        match self {
            Policy::None => None,
            Policy::Fixed(wc, wa) => Some((wc, wa)),
            Policy::Learning(ac) => Some((&ac.Wc, &ac.Wa)),
        }
    }

    fn reset(&mut self) {
        if let Policy::Learning(ac) = self {
            ac.reset();
        }
    }
}

/// No RL part, as a type: the policy of a RISE-only [`Tracker`] built by
/// [`ControllerSpec::build_rise_only`](super::ControllerSpec::build_rise_only).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct NoPolicy;

impl PolicyLaw for NoPolicy {
    #[inline]
    fn act(
        &mut self,
        _n: &Nominal,
        _e: &State,
        _phi: Real,
        _cut: Option<&(Wheels, Vec3)>,
    ) -> (Wheels, Vec3, Real, bool) {
        (Default::default(), Vec3::zeros(), 0.0, false)
    }

    fn weights(&self) -> Option<(&Weights, &Weights)> {
        None
    }

    fn reset(&mut self) {}
}

/// Feed-forward + RISE + RL (`P`: the RL part; [`Policy`] unless typed RISE-only).
#[derive(Debug, Clone, PartialEq)]
pub struct Tracker<P = Policy> {
    reference: Reference,
    nominal: Nominal,
    /// RISE term, if any
    pub rise: Option<Rise>,
    /// RL part
    pub policy: P,
    torque_limit: Real,
    /// the last command before the torque limit (N·m)
    last_raw: Wheels,
    /// what the actuators accepted of it, less it: ≠ 0 only where a limit cut it
    excess: Wheels,
}

impl<P: PolicyLaw> Tracker<P> {
    /// New tracker (`torque_limit = ∞` for none).
    pub fn new(
        reference: Reference,
        nominal: Nominal,
        rise: Option<Rise>,
        policy: P,
        torque_limit: Real,
    ) -> Result<Self, Error> {
        reference.validate()?;
        if torque_limit.is_finite() {
            positive("torque_limit", torque_limit)?;
        }
        Ok(Self {
            reference,
            nominal,
            rise,
            policy,
            torque_limit,
            last_raw: Wheels::zeros(),
            excess: Wheels::zeros(),
        })
    }

    /// The reference.
    pub fn reference(&self) -> &Reference {
        &self.reference
    }
}

impl<P: PolicyLaw> Controller for Tracker<P> {
    #[inline]
    fn step(&mut self, t: f64, x: &State) -> StepInfo {
        let r = self.reference.eval(t);
        self.step_with_reference(t, x, &r)
    }

    #[inline]
    fn step_with_reference(&mut self, _t: f64, x: &State, r: &RefSample) -> StepInfo {
        let n = self.nominal;
        let phi = x[2];
        let e = r.error_of(x);
        // (17) with the nominal model: g⁺(xr)(hr − f) = M0 q̈r (C0 = 0).
        let F_ff = n.M0_mul(&r.qdd);
        // The cut of the last command, as a generalised force (decisions 67, 68); exactly
        // zero, and skipped, while no limit acts, so the unlimited runs keep their bits.
        let cut = (self.excess != Wheels::zeros())
            .then(|| (self.excess, generalised_force(phi, n.r, n.L, &self.excess)));
        let chi = match &mut self.rise {
            Some(rise) => {
                if let Some((_, dF)) = &cut {
                    rise.unwind(dF);
                }
                rise.step(
                    &Vec3::new(-e[0], -e[1], -e[2]),
                    &Vec3::new(-e[3], -e[4], -e[5]),
                )
            }
            None => Vec3::zeros(),
        };
        let (u, F_rl, bellman, guard_rejected) = self.policy.act(&n, &e, phi, cut.as_ref());
        let raw = allocate(phi, n.r, n.L, &(F_ff + chi)) + u;
        let tau = saturate(&raw, self.torque_limit);
        self.last_raw = raw;
        self.excess = tau - raw;
        StepInfo {
            tau,
            F_ff,
            F_rl,
            chi,
            e,
            bellman,
            guard_rejected,
        }
    }

    #[inline]
    fn set_applied(&mut self, tau: &Wheels) {
        self.excess = tau - self.last_raw;
    }

    fn weights(&self) -> Option<(&Weights, &Weights)> {
        self.policy.weights()
    }

    fn reset(&mut self) {
        self.last_raw = Wheels::zeros();
        self.excess = Wheels::zeros();
        if let Some(r) = &mut self.rise {
            r.reset();
        }
        self.policy.reset();
    }
}

#[cfg(feature = "std")]
impl crate::checkpoint::Checkpoint for Tracker {
    fn save(&self, w: &mut crate::checkpoint::Writer) {
        w.tag("tracker");
        w.f64s(self.last_raw.as_slice());
        w.f64s(self.excess.as_slice());
        w.u64(u64::from(self.rise.is_some()));
        if let Some(r) = &self.rise {
            crate::checkpoint::Checkpoint::save(r, w);
        }
        match &self.policy {
            Policy::None => w.tag("none"),
            Policy::Fixed(..) => w.tag("fixed"),
            Policy::Learning(ac) => {
                w.tag("learning");
                crate::checkpoint::Checkpoint::save(ac, w);
            }
        }
    }
    fn load(&mut self, r: &mut crate::checkpoint::Reader<'_>) -> Result<(), Error> {
        r.tag("tracker")?;
        r.f64s(self.last_raw.as_mut_slice())?;
        r.f64s(self.excess.as_mut_slice())?;
        if r.u64()? != u64::from(self.rise.is_some()) {
            return r.tag("rise (not in this controller)");
        }
        if let Some(rise) = &mut self.rise {
            crate::checkpoint::Checkpoint::load(rise, r)?;
        }
        match &mut self.policy {
            Policy::None => r.tag("none"),
            Policy::Fixed(..) => r.tag("fixed"),
            Policy::Learning(ac) => {
                r.tag("learning")?;
                crate::checkpoint::Checkpoint::load(ac, r)
            }
        }
    }
}
