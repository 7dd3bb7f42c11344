//! The controllers' nominal model (spec item 10): `Rc = 0`, nominal `mb`, so
//! `M0 = diag(m11, m11, m33)` and `C0 = 0`; the RL input is the 4 wheel
//! torques with `R = r_u I4` (spec item 11).

use crate::dynamics::{MassMatrix, Vec3};
use crate::error::{positive, Error};
use crate::params::RobotParams;

/// Nominal model seen by the controllers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nominal {
    /// diagonal of `M0`
    pub m: Vec3,
    /// wheel radius (m)
    pub r: f64,
    /// lever arm `L = a + b` (m)
    pub L: f64,
    /// scalar of `R = r_u I4`
    pub R: f64,
    /// `s = diag(M0⁻¹ B R⁻¹ Bᵀ M0⁻¹)`, the lower block of `G R⁻¹ Gᵀ`
    pub s: Vec3,
}

impl Nominal {
    /// From robot parameters (nominal mass `p.mb`) and the input weight `R`.
    pub fn new(p: &RobotParams, R: f64) -> Result<Self, Error> {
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

    /// `M0 v`.
    #[inline]
    pub fn M0_mul(&self, v: &Vec3) -> Vec3 {
        self.m.component_mul(v)
    }
}
