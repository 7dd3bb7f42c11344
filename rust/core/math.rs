//! Scalar functions through `libm`, so the std and no_std builds compute the
//! same bits (the inherent `f64` methods exist only with std).

/// sin
#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}
/// cos
#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}
/// (sin, cos) together
#[inline]
pub fn sincos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}
/// square root
#[inline]
pub fn sqrt(x: f64) -> f64 {
    libm::sqrt(x)
}
/// hyperbolic tangent
#[inline]
pub fn tanh(x: f64) -> f64 {
    libm::tanh(x)
}
/// natural logarithm
#[inline]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}
/// atan2(y, x)
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}
/// |x|
#[inline]
pub fn abs(x: f64) -> f64 {
    libm::fabs(x)
}
/// sign with `sgn(0) = 0`, as RISE needs (eq. 19).
#[inline]
pub fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}
