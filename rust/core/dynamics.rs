//! The rigid-body terms of eq. (4)–(6): `M(Rc) q̈ + C(q, q̇, Rc) q̇ = B τ (+ COM-motion terms)`.
//!
//! `com` is the *physical* COM position `c` in the body frame (docs/decisions.md, decision 1): the
//! paper's printed `m13`, `m23` correspond to a COM at `−Rc`.

use crate::math::Real;

use crate::math::sincos;
use crate::params::RobotParams;
use nalgebra::{SMatrix, SVector, Vector2, Vector3, Vector4};

/// Plant state `[x, y, φ, ẋ, ẏ, φ̇]`, inertial frame.
pub type State = SVector<Real, 6>;
/// 3-vector (pose, generalised force).
pub type Vec3 = Vector3<Real>;
/// 2-vector (COM in the body frame).
pub type Vec2 = Vector2<Real>;
/// One value per wheel.
pub type Wheels = Vector4<Real>;
/// Input matrix `B(φ)` (3×4).
pub type InputMatrix = SMatrix<Real, 3, 4>;

/// `(sin φ, cos φ)`, computed once per evaluation and shared by every term.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rot {
    /// sin φ
    pub s: Real,
    /// cos φ
    pub c: Real,
}

impl Rot {
    /// Of the heading φ.
    #[inline]
    pub fn of(phi: Real) -> Self {
        let (s, c) = sincos(phi);
        Self { s, c }
    }
}

/// Signs of the wheel positions: wheel i sits at `(sx[i]·a, sy[i]·b)`.
pub const WHEEL_SX: [Real; 4] = [1.0, -1.0, -1.0, 1.0];
/// See [`WHEEL_SX`].
pub const WHEEL_SY: [Real; 4] = [-1.0, -1.0, 1.0, 1.0];

/// `B(φ)` of eq. (6) with `√2 l sin(π/4 − α) = L`: column i is the generalised
/// force of a unit torque on wheel i.
pub fn input_matrix(phi: Real, r: Real, L: Real) -> InputMatrix {
    let (s, c) = sincos(phi);
    let k = 1.0 / r;
    InputMatrix::new(
        -k * (c - s),
        -k * (c + s),
        k * (c - s),
        k * (c + s),
        -k * (s + c),
        -k * (s - c),
        k * (s + c),
        k * (s - c),
        -k * L,
        -k * L,
        -k * L,
        -k * L,
    )
}

/// `B τ` without forming `B`.
#[inline]
pub fn generalised_force(phi: Real, r: Real, L: Real, tau: &Wheels) -> Vec3 {
    generalised_force_rot(Rot::of(phi), r, L, tau)
}

/// [`generalised_force`] with `(sin φ, cos φ)` given.
#[inline]
pub fn generalised_force_rot(rot: Rot, r: Real, L: Real, tau: &Wheels) -> Vec3 {
    let Rot { s, c } = rot;
    let (cms, cps) = (c - s, c + s);
    let (t1, t2, t3, t4) = (tau[0], tau[1], tau[2], tau[3]);
    Vec3::new(
        (cms * (t3 - t1) + cps * (t4 - t2)) / r,
        (cps * (t3 - t1) + cms * (t2 - t4)) / r,
        -L * (t1 + t2 + t3 + t4) / r,
    )
}

/// Wheel speeds `θ̇ = Bᵀ q̇` (rad/s): the power `τᵀθ̇` equals `(Bτ)ᵀ q̇`.
#[inline]
pub fn wheel_speeds(phi: Real, r: Real, L: Real, qd: &Vec3) -> Wheels {
    wheel_speeds_rot(Rot::of(phi), r, L, qd)
}

/// [`wheel_speeds`] with `(sin φ, cos φ)` given.
#[inline]
pub fn wheel_speeds_rot(rot: Rot, r: Real, L: Real, qd: &Vec3) -> Wheels {
    let Rot { s, c } = rot;
    let (cms, cps) = (c - s, c + s);
    let (vx, vy, w) = (qd[0], qd[1], qd[2]);
    Wheels::new(
        (-cms * vx - cps * vy - L * w) / r,
        (-cps * vx + cms * vy - L * w) / r,
        (cms * vx + cps * vy - L * w) / r,
        (cps * vx - cms * vy - L * w) / r,
    )
}

/// `B⁺ F = (r²/4) Bᵀ diag(1, 1, 1/L²) F`, exact because `B Bᵀ = (4/r²) diag(1, 1, L²)`
/// for every φ (docs/decisions.md, decision 2).
#[inline]
pub fn allocate(phi: Real, r: Real, L: Real, F: &Vec3) -> Wheels {
    let k = r * r / 4.0;
    wheel_speeds(phi, r, L, &Vec3::new(F[0], F[1], F[2] / (L * L))) * k
}

/// The symmetric inertia matrix `M(Rc)` of eq. (4), stored by its four distinct entries
/// (`m12 = 0`, `m22 = m11`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassMatrix {
    /// m11 = m22
    pub m11: Real,
    /// m13 = m31
    pub m13: Real,
    /// m23 = m32
    pub m23: Real,
    /// m33
    pub m33: Real,
}

impl MassMatrix {
    /// `M(φ, c, mb)`: `m13 = −mb (cx sφ + cy cφ)`, `m23 = mb (cx cφ − cy sφ)`.
    pub fn new(p: &RobotParams, phi: Real, c: &Vec2, mb: Real) -> Self {
        Self::at(p, Rot::of(phi), c, mb)
    }

    /// [`MassMatrix::new`] with `(sin φ, cos φ)` given.
    #[inline]
    pub fn at(p: &RobotParams, rot: Rot, c: &Vec2, mb: Real) -> Self {
        let Rot { s, c: co } = rot;
        Self {
            m11: p.m11(mb),
            m13: -mb * (c[0] * s + c[1] * co),
            m23: mb * (c[0] * co - c[1] * s),
            m33: p.m33(mb, c.norm_squared()),
        }
    }

    /// Diagonal nominal inertia (COM at the centre).
    pub fn nominal(p: &RobotParams, mb: Real) -> Self {
        Self {
            m11: p.m11(mb),
            m13: 0.0,
            m23: 0.0,
            m33: p.m33(mb, 0.0),
        }
    }

    /// `M v`.
    #[inline]
    pub fn mul(&self, v: &Vec3) -> Vec3 {
        Vec3::new(
            self.m11 * v[0] + self.m13 * v[2],
            self.m11 * v[1] + self.m23 * v[2],
            self.m13 * v[0] + self.m23 * v[1] + self.m33 * v[2],
        )
    }

    /// `M⁻¹ f` in closed form through the Schur complement of the yaw entry,
    /// `m33 − (m13² + m23²)/m11 = m33 − mb²|c|²/m11 > 0`.
    #[inline]
    pub fn solve(&self, f: &Vec3) -> Vec3 {
        let inv11 = 1.0 / self.m11;
        let schur = self.m33 - (self.m13 * self.m13 + self.m23 * self.m23) * inv11;
        let phidd = (f[2] - (self.m13 * f[0] + self.m23 * f[1]) * inv11) / schur;
        Vec3::new(
            (f[0] - self.m13 * phidd) * inv11,
            (f[1] - self.m23 * phidd) * inv11,
            phidd,
        )
    }

    /// As a dense matrix (for tests and diagnostics).
    pub fn to_matrix(&self) -> nalgebra::Matrix3<Real> {
        nalgebra::Matrix3::new(
            self.m11, 0.0, self.m13, 0.0, self.m11, self.m23, self.m13, self.m23, self.m33,
        )
    }
}

/// `C(q, q̇, Rc) q̇` of eq. (5): the Christoffel form of `M`,
/// `[∂m13/∂φ φ̇², ∂m23/∂φ φ̇², 0]`.
#[inline]
pub fn coriolis(rot: Rot, phid: Real, c: &Vec2, mb: Real) -> Vec3 {
    let Rot { s, c: co } = rot;
    let w2 = phid * phid;
    Vec3::new(
        -mb * (c[0] * co - c[1] * s) * w2,
        -mb * (c[0] * s + c[1] * co) * w2,
        0.0,
    )
}

/// Terms of a moving COM that eq. (4) omits (docs/decisions.md, decision 5):
/// xy rows `mb [R c̈ + 2 φ̇ S R ċ]`, yaw row `mb [2 φ̇ cᵀċ + cx c̈y − cy c̈x]`.
#[inline]
pub fn com_motion(rot: Rot, phid: Real, c: &Vec2, cd: &Vec2, cdd: &Vec2, mb: Real) -> Vec3 {
    let Rot { s, c: co } = rot;
    // R c̈
    let rx = co * cdd[0] - s * cdd[1];
    let ry = s * cdd[0] + co * cdd[1];
    // S R ċ = (−(R ċ)_y, (R ċ)_x)
    let rcx = co * cd[0] - s * cd[1];
    let rcy = s * cd[0] + co * cd[1];
    Vec3::new(
        mb * (rx - 2.0 * phid * rcy),
        mb * (ry + 2.0 * phid * rcx),
        mb * (2.0 * phid * c.dot(cd) + c[0] * cdd[1] - c[1] * cdd[0]),
    )
}
