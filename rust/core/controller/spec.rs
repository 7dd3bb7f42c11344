//! Building a controller by name: the catalogue the bindings and sweeps use.

use super::{
    AcGains, ActorCritic, ComputedTorque, Controller, Extrapolation, Nominal, PdGains, Policy,
    Rise, RiseGains, StepInfo, Tracker,
};
use crate::basis::Weights;
use crate::dynamics::State;
use crate::error::Error;
use crate::params::RobotParams;
use crate::reference::Reference;

/// The controllers fmwr ships.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// RISE + actor–critic (the paper's controller)
    RiseAc,
    /// actor–critic with the robust cost, no RISE (the paper's baseline)
    RobustRl,
    /// RISE-AC's actor–critic without RISE (ablation)
    AcOnly,
    /// feed-forward + RISE (ablation)
    RiseOnly,
    /// RISE + fixed `W*` policy (the reference learning must match)
    RiseLqr,
    /// fixed `W*` policy, no RISE
    Lqr,
    /// nominal computed torque with PD gains
    ComputedTorque,
}

impl Kind {
    /// All names, in table order.
    pub const ALL: [Kind; 7] = [
        Kind::RiseAc,
        Kind::RobustRl,
        Kind::AcOnly,
        Kind::RiseOnly,
        Kind::RiseLqr,
        Kind::Lqr,
        Kind::ComputedTorque,
    ];

    /// The user-facing name.
    pub fn name(&self) -> &'static str {
        match self {
            Kind::RiseAc => "rise_ac",
            Kind::RobustRl => "robust_rl",
            Kind::AcOnly => "ac_only",
            Kind::RiseOnly => "rise_only",
            Kind::RiseLqr => "rise_lqr",
            Kind::Lqr => "lqr",
            Kind::ComputedTorque => "computed_torque",
        }
    }

    /// From a name.
    pub fn from_name(s: &str) -> Option<Kind> {
        Kind::ALL.iter().copied().find(|k| k.name() == s)
    }

    /// Has a RISE term.
    pub fn has_rise(&self) -> bool {
        matches!(self, Kind::RiseAc | Kind::RiseOnly | Kind::RiseLqr)
    }

    /// Table 1 gains for its actor–critic (RISE-AC column, or the baseline's).
    pub fn default_ac_gains(&self) -> AcGains {
        match self {
            Kind::RobustRl => AcGains::table1_robust_rl(),
            _ => AcGains::table1_rise_ac(),
        }
    }
}

/// Initial weights of a learning controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InitialWeights {
    /// `Ŵc = Ŵa = W*` (a stabilising start)
    Ideal,
    /// `Ŵc = Ŵa = 0`
    Zero,
    /// given
    Given(Weights, Weights),
}

/// Everything needed to build a controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerSpec {
    /// which
    pub kind: Kind,
    /// actor–critic gains (also fix `W*` for the `*lqr` controllers)
    pub ac: AcGains,
    /// learning mode (None: the paper's)
    pub extrapolation: Option<Extrapolation>,
    /// initial weights
    pub w0: InitialWeights,
    /// RISE gains
    pub rise: RiseGains,
    /// computed-torque gains
    pub pd: PdGains,
    /// per-wheel torque limit (N·m), ∞ for none
    pub torque_limit: f64,
}

impl ControllerSpec {
    /// Table 1 defaults for `kind`.
    pub fn new(kind: Kind) -> Self {
        Self {
            kind,
            ac: kind.default_ac_gains(),
            extrapolation: None,
            w0: InitialWeights::Ideal,
            rise: RiseGains::default(),
            pd: PdGains::default(),
            torque_limit: f64::INFINITY,
        }
    }

    /// The learning mode of docs/learning.md for an actor–critic `kind`: Bellman-error
    /// extrapolation with the defaults of [`Extrapolation`], the critic's weights
    /// learned from `Ŵc = Ŵa = 0`, the actor following the critic (`ηa1 = 8`,
    /// `ηa2 = 1e-4`, no D1 cross term: learning-notes pitfall 3).
    pub fn extrapolated(kind: Kind) -> Self {
        let mut s = Self::new(kind);
        s.extrapolation = Some(Extrapolation::default());
        s.w0 = InitialWeights::Zero;
        s.ac.cross_term = false;
        s.ac.eta_a1 = 8.0;
        s.ac.eta_a2 = 1e-4;
        s
    }

    /// Build it for a reference, the nominal parameters and the step.
    pub fn build(
        &self,
        reference: Reference,
        params: &RobotParams,
        dt: f64,
    ) -> Result<AnyController, Error> {
        let nominal = Nominal::new(params, self.ac.R)?;
        if self.kind == Kind::ComputedTorque {
            return Ok(AnyController::ComputedTorque(ComputedTorque::new(
                self.pd,
                reference,
                nominal,
                self.torque_limit,
            )?));
        }
        let rise = if self.kind.has_rise() {
            Some(Rise::new(self.rise, dt)?)
        } else {
            None
        };
        self.ac.validate()?;
        let W_star = ActorCritic::checked_ideal(&self.ac, &nominal)?;
        let policy = match self.kind {
            Kind::RiseOnly => Policy::None,
            Kind::RiseLqr | Kind::Lqr => Policy::Fixed(W_star, W_star),
            _ => {
                let (wc, wa) = match self.w0 {
                    InitialWeights::Ideal => (W_star, W_star),
                    InitialWeights::Zero => (Weights::zeros(), Weights::zeros()),
                    InitialWeights::Given(c, a) => (c, a),
                };
                Policy::Learning(ActorCritic::new(
                    self.ac,
                    self.extrapolation,
                    nominal,
                    dt,
                    wc,
                    wa,
                )?)
            }
        };
        Ok(AnyController::Tracker(Tracker::new(
            reference,
            nominal,
            rise,
            policy,
            self.torque_limit,
        )?))
    }

    /// `W*` for these gains and parameters (None for controllers without weights).
    pub fn ideal_weights(&self, params: &RobotParams) -> Result<Option<Weights>, Error> {
        if matches!(self.kind, Kind::ComputedTorque | Kind::RiseOnly) {
            return Ok(None);
        }
        let nominal = Nominal::new(params, self.ac.R)?;
        Ok(Some(ActorCritic::checked_ideal(&self.ac, &nominal)?))
    }
}

/// Any shipped controller (static dispatch).
#[derive(Debug, Clone, PartialEq)]
pub enum AnyController {
    /// feed-forward + RISE + RL
    Tracker(Tracker),
    /// computed torque
    ComputedTorque(ComputedTorque),
}

impl Controller for AnyController {
    #[inline]
    fn step(&mut self, t: f64, x: &State) -> StepInfo {
        match self {
            AnyController::Tracker(c) => c.step(t, x),
            AnyController::ComputedTorque(c) => c.step(t, x),
        }
    }
    fn weights(&self) -> Option<(&Weights, &Weights)> {
        match self {
            AnyController::Tracker(c) => c.weights(),
            AnyController::ComputedTorque(c) => c.weights(),
        }
    }
    fn reset(&mut self) {
        match self {
            AnyController::Tracker(c) => c.reset(),
            AnyController::ComputedTorque(c) => c.reset(),
        }
    }
}
