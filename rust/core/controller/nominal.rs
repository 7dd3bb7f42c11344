//! The controllers' nominal model (docs/decisions.md, decision 10): `Rc = 0`, nominal `mb`, so
//! `M0 = diag(m11, m11, m33)` and `C0 = 0`; the RL input is the 4 wheel
//! torques with `R = r_u I4` (decision 11).

use crate::math::Real;

use crate::basis::{grad_psi_t_times, Weights};
use crate::dynamics::{wheel_speeds, MassMatrix, State, Vec3, Wheels};
use crate::error::{positive, Error};
use crate::params::RobotParams;

/// Nominal model seen by the controllers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nominal {
    /// diagonal of `M0`
    pub m: Vec3,
    /// wheel radius (m)
    pub r: Real,
    /// lever arm `L = a + b` (m)
    pub L: Real,
    /// scalar of `R = r_u I4`
    pub R: Real,
    /// `s = diag(M0⁻¹ B R⁻¹ Bᵀ M0⁻¹)`, the lower block of `G R⁻¹ Gᵀ`
    pub s: Vec3,
}

impl Nominal {
    /// From robot parameters (nominal mass `p.mb`) and the input weight `R`.
    pub fn new(p: &RobotParams, R: Real) -> Result<Self, Error> {
        p.validate()?;
        positive("R", R)?;
        let M0 = MassMatrix::nominal(p, p.mb);
        let m = Vec3::new(M0.m11, M0.m11, M0.m33);
        let L = p.L();
        let k = 4.0 / (R * p.r * p.r);
        let s = Vec3::new(
            k / (m[0] * m[0]),
            k / (m[1] * m[1]),
            k * L * L / (m[2] * m[2]),
        );
        Ok(Self { m, r: p.r, L, R, s })
    }

    /// The policy (43) of weights `W` at error `e` and heading `φ`: wheel torques
    /// `û = −½ R⁻¹ Gᵀ ∇ψ(e)ᵀ W = −(1/(2R)) Bᵀ M0⁻¹ g_v` (`g_v`: velocity rows of
    /// `∇ψᵀW`) and the generalised force `B û = −(2/(R r²)) diag(1, 1, L²) M0⁻¹ g_v`.
    #[inline]
    pub fn policy(&self, e: &State, phi: Real, W: &Weights) -> (Wheels, Vec3) {
        let g = grad_psi_t_times(e, W);
        self.policy_from_grad(&Vec3::new(g[3], g[4], g[5]), phi)
    }

    /// [`Nominal::policy`] from `g_v` already computed.
    #[inline]
    pub fn policy_from_grad(&self, gv: &Vec3, phi: Real) -> (Wheels, Vec3) {
        let f = gv.component_div(&self.m) * (-0.5 / self.R);
        let k = 4.0 / (self.r * self.r);
        (
            wheel_speeds(phi, self.r, self.L, &f),
            Vec3::new(k * f[0], k * f[1], k * self.L * self.L * f[2]),
        )
    }

    /// `M0 v`.
    #[inline]
    pub fn M0_mul(&self, v: &Vec3) -> Vec3 {
        self.m.component_mul(v)
    }
}
