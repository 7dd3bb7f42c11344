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

unary! {
    /// sin
    sin => sin, sinf;
    /// cos
    cos => cos, cosf;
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
        libm::sincosf(x)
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
