//! The scalar type of the core and its functions through `libm`, so the std and
//! no_std builds compute the same bits (the inherent float methods exist only
//! with std).
//!
//! [`Real`] is `f64` unless the crate's `f32` feature is on (a firmware for a
//! part with a single-precision FPU; docs/firmware.md, docs/decisions.md,
//! decision 91). Time is not a `Real`: it stays `f64` everywhere (an hour at
//! 1 kHz is 3.6·10⁶ steps, beyond `f32`'s 2²⁴ exact integers), and a time enters
//! the arithmetic through [`at`] after the phase it sets has been formed in `f64`.

/// The scalar of states, gains, weights and torques.
#[cfg(not(feature = "f32"))]
pub type Real = f64;
/// The scalar of states, gains, weights and torques.
#[cfg(feature = "f32")]
pub type Real = f32;

/// The constants of [`Real`] (π, π/2, …).
pub mod consts {
    #[cfg(feature = "f32")]
    pub use core::f32::consts::*;
    #[cfg(not(feature = "f32"))]
    pub use core::f64::consts::*;
}

/// True when the core was built with `Real = f32`.
pub const SINGLE_PRECISION: bool = cfg!(feature = "f32");

/// A time, or a phase formed from one in `f64`, as a [`Real`] (rounded in `f32`).
#[inline]
#[allow(clippy::unnecessary_cast)] // the identity in the f64 build
pub fn at(t: f64) -> Real {
    t as Real
}

/// The argument `x` (rad) of a sine or cosine, formed in `f64` from a time, as a
/// [`Real`]: in `f32` reduced to [−π, π] first, so the phase of an hour-long run
/// keeps its resolution (the identity in the `f64` build).
#[inline]
pub fn angle(x: f64) -> Real {
    #[cfg(not(feature = "f32"))]
    {
        x
    }
    #[cfg(feature = "f32")]
    {
        libm::remainder(x, core::f64::consts::TAU) as Real
    }
}

/// A [`Real`] widened to `f64` (exact).
#[inline]
#[allow(clippy::useless_conversion)] // the identity in the f64 build
pub fn wide(x: Real) -> f64 {
    f64::from(x)
}

// The libm function of each precision: `$d` for f64, `$s` for f32.
macro_rules! unary {
    ($(#[$doc:meta] $name:ident => $d:ident, $s:ident;)*) => {$(
        #[$doc]
        #[inline]
        pub fn $name(x: Real) -> Real {
            #[cfg(not(feature = "f32"))]
            {
                libm::$d(x)
            }
            #[cfg(feature = "f32")]
            {
                libm::$s(x)
            }
        }
    )*};
}

/// sin
#[inline]
pub fn sin(x: Real) -> Real {
    sincos(x).0
}

/// cos
#[inline]
pub fn cos(x: Real) -> Real {
    sincos(x).1
}

unary! {
    /// square root
    sqrt => sqrt, sqrtf;
    /// hyperbolic tangent
    tanh => tanh, tanhf;
    /// natural logarithm
    ln => log, logf;
    /// exp
    exp => exp, expf;
    /// |x|
    abs => fabs, fabsf;
    /// nearest integer, halves away from zero
    round => round, roundf;
}

/// (sin, cos) together
#[inline]
pub fn sincos(x: Real) -> (Real, Real) {
    #[cfg(not(feature = "f32"))]
    {
        libm::sincos(x)
    }
    #[cfg(feature = "f32")]
    {
        sincos_f32(x)
    }
}

/// `(sin x, cos x)` in `f32` arithmetic only (decision 94). `libm::sincosf` evaluates
/// its kernel and argument reduction in `f64`, which a single-precision FPU does in
/// software: 2,800 instructions per call on a Cortex-M4F, against ~60 here. Cody–Waite
/// reduction by π/2 in three parts (the first with 8 significant bits, so `k·π/2`'s
/// first part is exact for `|k| < 2¹⁶`) and the Cephes minimax polynomials on
/// [−π/4, π/4]; beyond `|x| = 8192` (or for NaN and ∞) it is `libm::sincosf`'s answer.
/// `tests/precision.rs` bounds its error against `f64`.
#[cfg(feature = "f32")]
#[inline]
pub fn sincos_f32(x: f32) -> (f32, f32) {
    const FRAC_2_PI: f32 = core::f32::consts::FRAC_2_PI;
    const PIO2_1: f32 = 1.570_312_5;
    const PIO2_2: f32 = 4.837_513e-4;
    const PIO2_3: f32 = 7.549_79e-8;
    if !(libm::fabsf(x) <= 8192.0) {
        return libm::sincosf(x);
    }
    let q = x * FRAC_2_PI;
    // nearest integer, halves away from zero (|q| < 2¹³ fits an i32)
    let k = (q + if q >= 0.0 { 0.5 } else { -0.5 }) as i32;
    let kf = k as f32;
    let r = ((x - kf * PIO2_1) - kf * PIO2_2) - kf * PIO2_3;
    let z = r * r;
    let s = ((-1.951_529_6e-4 * z + 8.332_161e-3) * z - 1.666_665_5e-1) * z * r + r;
    let c = ((2.443_315_7e-5 * z - 1.388_731_6e-3) * z + 4.166_664_6e-2) * z * z - 0.5 * z + 1.0;
    match k & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// atan2(y, x)
#[inline]
pub fn atan2(y: Real, x: Real) -> Real {
    #[cfg(not(feature = "f32"))]
    {
        libm::atan2(y, x)
    }
    #[cfg(feature = "f32")]
    {
        libm::atan2f(y, x)
    }
}

/// hypot(x, y) = √(x² + y²) without overflow
#[inline]
pub fn hypot(x: Real, y: Real) -> Real {
    #[cfg(not(feature = "f32"))]
    {
        libm::hypot(x, y)
    }
    #[cfg(feature = "f32")]
    {
        libm::hypotf(x, y)
    }
}

/// sign with `sgn(0) = 0`, as RISE needs (eq. 19).
#[inline]
pub fn sgn(x: Real) -> Real {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}
