//! Ideal weights `W*`: the discounted Riccati solution of the nominal error
//! dynamics (docs/decisions.md, decision 12; docs/learning.md on what the learning converges to).
//!
//! With the nominal model (`Rc = 0`) the error dynamics are `ė = A e + G u`,
//! `A = [[0, I], [0, 0]]`, and `G R⁻¹ Gᵀ = diag(0, 0, 0, s)` with
//! `s_k = (4 / (R r²)) [1, 1, L²]_k / m_k²` independent of φ. The discounted
//! HJB `eᵀQ'e − γV + ∇Vᵀ(Ae + Gu*) + u*ᵀRu* = 0` with `V = eᵀPe` is the CARE
//! `ĀᵀP + PĀ − P D P + Q' = 0`, `Ā = A − (γ/2) I`, `D = G R⁻¹ Gᵀ`, `Q' = Q + kM² I`,
//! which splits into three independent 2×2 problems (one per channel).

use crate::math::Real;

use crate::basis::{Mat6, P_to_weights, Weights};
use crate::math::sqrt;

/// Stabilising solution `[p1, p2, p3]` of the 2×2 discounted CARE for
/// `ẋ1 = x2, ẋ2 = v`, cost `q1 x1² + q2 x2² + v²/s`, discount γ.
///
/// Equations (g = γ/2): `q1 − 2g p1 − s p2² = 0`, `p1 − 2g p2 − s p2 p3 = 0`,
/// `q2 + 2 p2 − 2g p3 − s p3² = 0`. Eliminating `p3` and `p1` leaves one
/// decreasing function of `p2 ≥ 0`; its root is found by bisection.
pub fn care_channel(q1: Real, q2: Real, s: Real, gamma: Real) -> [Real; 3] {
    let g = 0.5 * gamma;
    let p3_of = |p2: Real| (-g + sqrt(g * g + s * (2.0 * p2 + q2))) / s;
    let f = |p2: Real| q1 - s * p2 * p2 - 2.0 * g * p2 * (2.0 * g + s * p3_of(p2));
    let (mut lo, mut hi) = (0.0 as Real, sqrt(q1 / s));
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-16 * hi {
            break;
        }
    }
    let p2 = 0.5 * (lo + hi);
    let p3 = p3_of(p2);
    [p2 * (2.0 * g + s * p3), p2, p3]
}

/// `P*` (6×6) for diagonal `Q` (6 entries), `kM`, per-channel `s`, discount `γ`.
pub fn ideal_P(Q: &[Real; 6], k_M: Real, s: &[Real; 3], gamma: Real) -> Mat6 {
    let mut P = Mat6::zeros();
    for k in 0..3 {
        let q1 = Q[k] + k_M * k_M;
        let q2 = Q[k + 3] + k_M * k_M;
        let [p1, p2, p3] = care_channel(q1, q2, s[k], gamma);
        P[(k, k)] = p1;
        P[(k, k + 3)] = p2;
        P[(k + 3, k)] = p2;
        P[(k + 3, k + 3)] = p3;
    }
    P
}

/// `W*` in the basis of [`crate::basis`].
pub fn ideal_weights(Q: &[Real; 6], k_M: Real, s: &[Real; 3], gamma: Real) -> Weights {
    P_to_weights(&ideal_P(Q, k_M, s, gamma))
}
