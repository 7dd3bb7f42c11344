//! The RISE term of eq. (19) (docs/decisions.md, decision 16), a 3-channel generalised force:
//! `e1 = qr − q`, `e2 = ė1 + λ1 e1`,
//! `χ(t) = (ks + 1)(e2(t) − e2(0)) + ∫0^t [(ks + 1) λ2 e2 + β1 sgn(e2)] dτ`.
//! The integral is a left Riemann sum at the control step (the integrand at
//! step k enters χ from step k + 1), which keeps χ(0) = 0 exactly.
//!
//! Anti-windup (docs/decisions.md, decision 67): back-calculation at the control
//! step. When the actuators cut the last command by `Δτ` (wheel torques), the
//! integral takes `anti_windup · B(φ) Δτ` before χ is formed, so with
//! `anti_windup = 1` the command leaves the limit as soon as the error asks for less.

use crate::math::Real;

use crate::dynamics::Vec3;
use crate::error::{non_negative, positive, Error};
use crate::math::sgn;

/// RISE gains, Table 1 as default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RiseGains {
    /// λ1 (diagonal, 1/s)
    pub lambda1: Vec3,
    /// λ2 (1/s)
    pub lambda2: Real,
    /// β1 (N, N·m)
    pub beta1: Real,
    /// ks (N·s/m)
    pub ks: Real,
    /// fraction of the actuators' cut that the integral gives back each control step,
    /// in [0, 1] (1: all of it; 0: no anti-windup). Not in the paper.
    pub anti_windup: Real,
}

crate::fields!(RiseGains, "RiseGains" {
    "lambda1" => lambda1,
    "lambda2" => lambda2,
    "beta1" => beta1,
    "ks" => ks,
    "anti_windup" => anti_windup,
});

impl Default for RiseGains {
    fn default() -> Self {
        Self {
            lambda1: Vec3::new(4.0, 4.0, 4.0),
            lambda2: 50.0,
            beta1: 6.0,
            ks: 100.0,
            anti_windup: 1.0,
        }
    }
}

impl RiseGains {
    /// The gains Table 1 of the paper lists for RISE.
    pub const TABLE1_KEYS: &'static [&'static str] = &["lambda1", "lambda2", "beta1", "ks"];

    /// Range checks.
    pub fn validate(&self) -> Result<(), Error> {
        for l in self.lambda1.iter() {
            positive("lambda1", *l)?;
        }
        non_negative("lambda2", self.lambda2)?;
        non_negative("beta1", self.beta1)?;
        non_negative("ks", self.ks)?;
        crate::error::within("anti_windup", self.anti_windup, 0.0, 1.0, "in [0, 1]")?;
        Ok(())
    }
}

/// RISE state: `e2(0)` and the running integral.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rise {
    /// gains
    pub gains: RiseGains,
    dt: Real,
    e2_0: Option<Vec3>,
    integral: Vec3,
}

impl Rise {
    /// New RISE term for step `dt`.
    pub fn new(gains: RiseGains, dt: Real) -> Result<Self, Error> {
        gains.validate()?;
        positive("dt", dt)?;
        Ok(Self {
            gains,
            dt,
            e2_0: None,
            integral: Vec3::zeros(),
        })
    }

    /// χ at this step from `e1 = qr − q`, `ė1 = q̇r − q̇`.
    #[inline]
    pub fn step(&mut self, e1: &Vec3, e1_dot: &Vec3) -> Vec3 {
        let g = &self.gains;
        let e2 = e1_dot + g.lambda1.component_mul(e1);
        let e2_0 = *self.e2_0.get_or_insert(e2);
        let k = g.ks + 1.0;
        let chi = (e2 - e2_0) * k + self.integral;
        self.integral += (e2 * (k * g.lambda2) + e2.map(sgn) * g.beta1) * self.dt;
        chi
    }

    /// Back-calculation: give the integral `anti_windup · dF`, the generalised force
    /// `B(φ) Δτ` by which the actuators cut the last command (decision 67).
    #[inline]
    pub fn unwind(&mut self, dF: &Vec3) {
        self.integral += dF * self.gains.anti_windup;
    }

    /// Forget `e2(0)` and the integral.
    pub fn reset(&mut self) {
        self.e2_0 = None;
        self.integral = Vec3::zeros();
    }
}

#[cfg(feature = "std")]
impl crate::checkpoint::Checkpoint for Rise {
    fn save(&self, w: &mut crate::checkpoint::Writer) {
        w.tag("rise");
        w.u64(u64::from(self.e2_0.is_some()));
        w.f64s(self.e2_0.unwrap_or_default().as_slice());
        w.f64s(self.integral.as_slice());
    }
    fn load(&mut self, r: &mut crate::checkpoint::Reader<'_>) -> Result<(), Error> {
        r.tag("rise")?;
        let some = r.u64()?;
        let mut e2 = Vec3::zeros();
        r.f64s(e2.as_mut_slice())?;
        self.e2_0 = (some == 1).then_some(e2);
        r.f64s(self.integral.as_mut_slice())
    }
}
