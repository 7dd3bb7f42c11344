//! Building a controller by name: the catalogue the bindings and sweeps use.

use crate::math::Real;

use super::{
    AcGains, ActorCritic, ComputedTorque, Controller, Extrapolation, NoPolicy, Nominal, PdGains,
    Policy, Rise, RiseGains, StGains, StepInfo, SuperTwisting, Tracker,
};
use crate::basis::{Weights, NW};
use crate::dynamics::{State, Wheels};
use crate::error::Error;
use crate::fields::{FieldKind, FieldValue, Fields, Value};
use crate::params::RobotParams;
use crate::reference::{RefSample, Reference};
use crate::rng::{derive_seed, STREAM_EXTRAPOLATION};

crate::named_enum! {
    /// The controllers fmwr ships.
    pub enum Kind {
        /// RISE + actor–critic (the paper's controller)
        RiseAc = "rise_ac",
        /// actor–critic with the robust cost, no RISE (the paper's baseline)
        RobustRl = "robust_rl",
        /// RISE-AC's actor–critic without RISE (ablation)
        AcOnly = "ac_only",
        /// feed-forward + RISE (ablation)
        RiseOnly = "rise_only",
        /// RISE + fixed `W*` policy (the reference learning must match)
        RiseLqr = "rise_lqr",
        /// fixed `W*` policy, no RISE
        Lqr = "lqr",
        /// nominal computed torque with PD gains
        ComputedTorque = "computed_torque",
        /// super-twisting sliding mode on the nominal model (docs/decisions.md, decision 61)
        SuperTwisting = "super_twisting",
    }
}

crate::named_enum! {
    /// How an actor–critic learns.
    pub enum LearningMode {
        /// the paper's laws: the Bellman error at the current error only
        Paper = "paper",
        /// Bellman-error extrapolation (docs/learning.md)
        Extrapolated = "extrapolated",
    }
}

/// The controllers whose columns Table 1 of the paper prints.
pub const TABLE1_FAMILIES: [Kind; 2] = [Kind::RiseAc, Kind::RobustRl];

/// The spec's own keys (the others belong to a gain struct's table).
const TORQUE_LIMIT: &str = "torque_limit";
const W0: &str = "w0";
const LEARNING: &str = "learning";
const NONE: &[&str] = &[];

impl Kind {
    /// Has an online actor–critic (takes `learning=`).
    pub fn learns(self) -> bool {
        matches!(self, Kind::RiseAc | Kind::RobustRl | Kind::AcOnly)
    }

    /// Has a RISE term.
    pub fn has_rise(self) -> bool {
        matches!(self, Kind::RiseAc | Kind::RiseOnly | Kind::RiseLqr)
    }

    /// Holds critic and actor weights (learned or the fixed `W*`).
    pub fn has_weights(self) -> bool {
        !matches!(
            self,
            Kind::ComputedTorque | Kind::RiseOnly | Kind::SuperTwisting
        )
    }

    /// Table 1 gains for its actor–critic (RISE-AC column, or the baseline's).
    pub fn default_ac_gains(self) -> AcGains {
        match self {
            Kind::RobustRl => AcGains::table1_robust_rl(),
            _ => AcGains::table1_rise_ac(),
        }
    }

    /// The gain keys this controller accepts, in schema order.
    pub fn gain_keys(self) -> impl Iterator<Item = &'static str> {
        let rise = if self.has_rise() {
            RiseGains::KEYS
        } else {
            NONE
        };
        let groups: [&'static [&'static str]; 6] = match self {
            Kind::ComputedTorque => [&[TORQUE_LIMIT], PdGains::KEYS, NONE, NONE, NONE, NONE],
            Kind::SuperTwisting => [&[TORQUE_LIMIT], StGains::KEYS, NONE, NONE, NONE, NONE],
            Kind::RiseOnly => [
                &[TORQUE_LIMIT],
                rise,
                AcGains::RICCATI_KEYS,
                NONE,
                NONE,
                NONE,
            ],
            Kind::RiseLqr | Kind::Lqr => [
                &[TORQUE_LIMIT],
                AcGains::RICCATI_KEYS,
                rise,
                NONE,
                NONE,
                NONE,
            ],
            Kind::RiseAc | Kind::RobustRl | Kind::AcOnly => [
                &[TORQUE_LIMIT],
                AcGains::KEYS,
                &[W0],
                &[LEARNING],
                Extrapolation::KEYS,
                rise,
            ],
        };
        groups.into_iter().flatten().copied()
    }

    /// Does it accept the gain `key`?
    pub fn accepts(self, key: &str) -> bool {
        self.gain_keys().any(|k| k == key)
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

impl InitialWeights {
    /// The names of the named starts.
    pub const NAMES: &'static [&'static str] = &["ideal", "zero"];

    /// The name of a named start (None for given weights).
    pub fn name(&self) -> Option<&'static str> {
        match self {
            InitialWeights::Ideal => Some("ideal"),
            InitialWeights::Zero => Some("zero"),
            InitialWeights::Given(..) => None,
        }
    }

    /// A named start.
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "ideal" => Some(InitialWeights::Ideal),
            "zero" => Some(InitialWeights::Zero),
            _ => None,
        }
    }
}

impl FieldValue for InitialWeights {
    const KIND: FieldKind = FieldKind::NameOrPair {
        names: Self::NAMES,
        len: NW,
    };
    fn to_value(&self) -> Value<'_> {
        match self {
            InitialWeights::Given(c, a) => Value::WeightPair(c.as_slice(), a.as_slice()),
            named => Value::Name(named.name().unwrap_or_default()),
        }
    }
    fn from_value(key: &'static str, v: Value<'_>) -> Result<Self, Error> {
        match v {
            Value::Name(s) => Self::from_name(s).ok_or(Error::UnknownName {
                name: key,
                names: Self::NAMES,
            }),
            Value::WeightPair(c, a) => {
                for w in [c, a] {
                    if w.len() != NW {
                        return Err(Error::WrongLength {
                            name: key,
                            expected: NW,
                            got: w.len(),
                        });
                    }
                    if let Some(bad) = w.iter().find(|x| !x.is_finite()) {
                        return Err(Error::InvalidParameter {
                            name: key,
                            value: *bad,
                            expected: "finite weights",
                        });
                    }
                }
                Ok(InitialWeights::Given(
                    Weights::from_column_slice(c),
                    Weights::from_column_slice(a),
                ))
            }
            _ => Err(Error::WrongType {
                name: key,
                expected: Self::KIND.expected(),
            }),
        }
    }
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
    /// super-twisting gains
    pub st: StGains,
    /// per-wheel torque limit (N·m), ∞ for none
    pub torque_limit: Real,
}

impl ControllerSpec {
    /// Extrapolation points of the learning mode (0 for the paper's laws): the
    /// controller's step costs about `1 + n_points` plain steps.
    pub fn n_points(&self) -> usize {
        self.extrapolation.map_or(0, |x| x.n_points)
    }

    /// Table 1 defaults for `kind`.
    pub fn new(kind: Kind) -> Self {
        Self {
            kind,
            ac: kind.default_ac_gains(),
            extrapolation: None,
            w0: InitialWeights::Ideal,
            rise: RiseGains::default(),
            pd: PdGains::default(),
            st: StGains::default(),
            torque_limit: Real::INFINITY,
        }
    }

    /// The learning mode of docs/learning.md for an actor–critic `kind`: Bellman-error
    /// extrapolation with the defaults of [`Extrapolation`], the critic's weights
    /// learned from `Ŵc = Ŵa = 0`, the actor following the critic (`ηa1 = 8`,
    /// `ηa2 = 1e-4`, no D1 cross term: docs/decisions.md, decision 23).
    pub fn extrapolated(kind: Kind) -> Self {
        let mut s = Self::new(kind);
        s.extrapolation = Some(Extrapolation::default());
        s.w0 = InitialWeights::Zero;
        s.ac.cross_term = false;
        s.ac.eta_a1 = 8.0;
        s.ac.eta_a2 = 1e-4;
        s.ac.when_saturated = super::WhenSaturated::Applied;
        s
    }

    /// The defaults of `kind` in learning mode `mode` (the mode changes the
    /// defaults of other gains, so it comes first).
    pub fn with_learning(kind: Kind, mode: LearningMode) -> Result<Self, Error> {
        match mode {
            LearningMode::Paper => Ok(Self::new(kind)),
            #[cfg(not(feature = "learning"))]
            LearningMode::Extrapolated if kind.learns() => Err(Error::NotApplicable {
                name: "learning='extrapolated'",
                applies: "fmwr-core built with its `learning` feature",
            }),
            LearningMode::Extrapolated if kind.learns() => Ok(Self::extrapolated(kind)),
            LearningMode::Extrapolated => Err(Error::NotApplicable {
                name: "learning='extrapolated'",
                applies: "actor-critic controllers",
            }),
        }
    }

    /// Its learning mode.
    pub fn learning(&self) -> LearningMode {
        if self.extrapolation.is_some() {
            LearningMode::Extrapolated
        } else {
            LearningMode::Paper
        }
    }

    /// What the gain `key` accepts (None for a key no controller has).
    pub fn field_kind(key: &str) -> Option<FieldKind> {
        match key {
            TORQUE_LIMIT => Some(FieldKind::OptionalReal),
            W0 => Some(InitialWeights::KIND),
            LEARNING => Some(LearningMode::KIND),
            _ => AcGains::field(key)
                .or_else(|| Extrapolation::field(key))
                .or_else(|| RiseGains::field(key))
                .or_else(|| PdGains::field(key))
                .or_else(|| StGains::field(key))
                .map(|f| f.kind),
        }
    }

    /// Set one gain by its user-facing key. The key must be one [`Kind::gain_keys`]
    /// lists; `learning` only restates the mode the spec was made with
    /// ([`ControllerSpec::with_learning`]). Ranges are checked by [`ControllerSpec::validate`].
    pub fn set(&mut self, key: &str, v: Value<'_>) -> Result<(), Error> {
        if !self.kind.accepts(key) {
            return Err(Error::UnknownField {
                table: "controller",
            });
        }
        match key {
            TORQUE_LIMIT => {
                self.torque_limit = match v {
                    Value::Null => Real::INFINITY,
                    v => Real::from_value(TORQUE_LIMIT, v)?,
                }
            }
            W0 => self.w0 = InitialWeights::from_value(W0, v)?,
            LEARNING => {
                if LearningMode::from_value(LEARNING, v)? != self.learning() {
                    return Err(Error::NotApplicable {
                        name: LEARNING,
                        applies:
                            "ControllerSpec::with_learning (a spec's mode is fixed when it is made)",
                    });
                }
            }
            _ => {
                if let Some(f) = Extrapolation::field(key) {
                    return match self.extrapolation.as_mut() {
                        Some(x) => x.set(key, v),
                        None => Err(Error::NotApplicable {
                            name: f.key,
                            applies: "learning='extrapolated'",
                        }),
                    };
                }
                if AcGains::field(key).is_some() {
                    return self.ac.set(key, v);
                }
                if RiseGains::field(key).is_some() {
                    return self.rise.set(key, v);
                }
                if StGains::field(key).is_some() {
                    return self.st.set(key, v);
                }
                return self.pd.set(key, v);
            }
        }
        Ok(())
    }

    /// Read one gain by its user-facing key (None for a key `kind` does not take).
    pub fn get(&self, key: &str) -> Option<Value<'_>> {
        if !self.kind.accepts(key) {
            return None;
        }
        match key {
            TORQUE_LIMIT => Some(if self.torque_limit.is_finite() {
                Value::Real(self.torque_limit)
            } else {
                Value::Null
            }),
            W0 => Some(self.w0.to_value()),
            LEARNING => Some(Value::Name(self.learning().name())),
            _ => self
                .ac
                .get(key)
                .or_else(|| self.extrapolation.as_ref().and_then(|x| x.get(key)))
                .or_else(|| self.rise.get(key))
                .or_else(|| self.pd.get(key))
                .or_else(|| self.st.get(key)),
        }
    }

    /// Range checks of every gain.
    pub fn validate(&self) -> Result<(), Error> {
        self.ac.validate()?;
        if let Some(x) = &self.extrapolation {
            x.validate()?;
        }
        self.rise.validate()?;
        self.pd.validate()?;
        self.st.validate()?;
        if self.torque_limit.is_nan() || self.torque_limit <= 0.0 {
            return Err(Error::InvalidParameter {
                name: TORQUE_LIMIT,
                value: self.torque_limit,
                expected: "> 0 N·m or None",
            });
        }
        Ok(())
    }

    /// The spec for a run seeded by `seed`: its extrapolation points are drawn from
    /// the run's stream [`STREAM_EXTRAPOLATION`](crate::rng::STREAM_EXTRAPOLATION).
    pub fn seeded(mut self, seed: u64) -> Self {
        if let Some(x) = self.extrapolation.as_mut() {
            x.seed = derive_seed(seed, STREAM_EXTRAPOLATION);
        }
        self
    }

    /// Build it for a reference, the nominal parameters and the step.
    pub fn build(
        &self,
        reference: Reference,
        params: &RobotParams,
        dt: Real,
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
        if self.kind == Kind::SuperTwisting {
            return Ok(AnyController::SuperTwisting(SuperTwisting::new(
                self.st,
                reference,
                nominal,
                self.torque_limit,
                dt,
            )?));
        }
        let (rise, W_star) = self.rise_and_ideal(&nominal, dt)?;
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

    /// The RISE term (if the kind has one) and `W*`, with the checks every tracker
    /// kind's build makes in this order.
    fn rise_and_ideal(
        &self,
        nominal: &Nominal,
        dt: Real,
    ) -> Result<(Option<Rise>, Weights), Error> {
        let rise = if self.kind.has_rise() {
            Some(Rise::new(self.rise, dt)?)
        } else {
            None
        };
        self.ac.validate()?;
        let W_star = ActorCritic::checked_ideal(&self.ac, nominal)?;
        Ok((rise, W_star))
    }

    /// [`ControllerSpec::build`] for a `rise_only` spec, as its own type: the same
    /// checks and the same bits per step, but the returned type holds no policy, so a
    /// firmware that calls only this links neither the actor–critic nor the other
    /// kinds (docs/decisions.md, decision 95). Refused for any other kind.
    pub fn build_rise_only(
        &self,
        reference: Reference,
        params: &RobotParams,
        dt: Real,
    ) -> Result<Tracker<NoPolicy>, Error> {
        if self.kind != Kind::RiseOnly {
            return Err(Error::NotApplicable {
                name: "build_rise_only",
                applies: "a rise_only spec (ControllerSpec::build builds the others)",
            });
        }
        let nominal = Nominal::new(params, self.ac.R)?;
        let (rise, _) = self.rise_and_ideal(&nominal, dt)?;
        Tracker::new(reference, nominal, rise, NoPolicy, self.torque_limit)
    }

    /// `W*` for these gains and parameters (None for controllers without weights).
    pub fn ideal_weights(&self, params: &RobotParams) -> Result<Option<Weights>, Error> {
        if !self.kind.has_weights() {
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
    /// super-twisting sliding mode
    SuperTwisting(SuperTwisting),
}

impl AnyController {
    /// Its own reference (what [`Controller::step`] tracks).
    pub fn reference(&self) -> &Reference {
        match self {
            AnyController::Tracker(c) => c.reference(),
            AnyController::ComputedTorque(c) => c.reference(),
            AnyController::SuperTwisting(c) => c.reference(),
        }
    }
}

impl Controller for AnyController {
    #[inline]
    fn step(&mut self, t: f64, x: &State) -> StepInfo {
        match self {
            AnyController::Tracker(c) => c.step(t, x),
            AnyController::ComputedTorque(c) => c.step(t, x),
            AnyController::SuperTwisting(c) => c.step(t, x),
        }
    }
    #[inline]
    fn step_with_reference(&mut self, t: f64, x: &State, r: &RefSample) -> StepInfo {
        match self {
            AnyController::Tracker(c) => c.step_with_reference(t, x, r),
            AnyController::ComputedTorque(c) => c.step_with_reference(t, x, r),
            AnyController::SuperTwisting(c) => c.step_with_reference(t, x, r),
        }
    }
    #[inline]
    fn set_applied(&mut self, tau: &Wheels) {
        match self {
            AnyController::Tracker(c) => c.set_applied(tau),
            AnyController::ComputedTorque(c) => c.set_applied(tau),
            AnyController::SuperTwisting(c) => c.set_applied(tau),
        }
    }
    fn weights(&self) -> Option<(&Weights, &Weights)> {
        match self {
            AnyController::Tracker(c) => c.weights(),
            AnyController::ComputedTorque(c) => c.weights(),
            AnyController::SuperTwisting(c) => c.weights(),
        }
    }
    fn reset(&mut self) {
        match self {
            AnyController::Tracker(c) => c.reset(),
            AnyController::ComputedTorque(c) => c.reset(),
            AnyController::SuperTwisting(c) => c.reset(),
        }
    }
}

#[cfg(feature = "std")]
impl crate::checkpoint::Checkpoint for AnyController {
    fn save(&self, w: &mut crate::checkpoint::Writer) {
        match self {
            AnyController::Tracker(c) => crate::checkpoint::Checkpoint::save(c, w),
            AnyController::ComputedTorque(c) => crate::checkpoint::Checkpoint::save(c, w),
            AnyController::SuperTwisting(c) => crate::checkpoint::Checkpoint::save(c, w),
        }
    }
    fn load(&mut self, r: &mut crate::checkpoint::Reader<'_>) -> Result<(), Error> {
        match self {
            AnyController::Tracker(c) => crate::checkpoint::Checkpoint::load(c, r),
            AnyController::ComputedTorque(c) => crate::checkpoint::Checkpoint::load(c, r),
            AnyController::SuperTwisting(c) => crate::checkpoint::Checkpoint::load(c, r),
        }
    }
}
