//! The critic basis `ψ(e)`: the 21 products `ei ej` (i ≤ j) of the 6-dim error
//! (docs/decisions.md, decision 12). `V = Wᵀψ(e) = eᵀ P e` with `P_ii = W_ii`, `P_ij = W_ij / 2`.

use crate::math::Real;

use crate::dynamics::State;
use nalgebra::{SMatrix, SVector};

/// Number of basis functions.
pub const NW: usize = 21;
/// A weight vector.
pub type Weights = SVector<Real, NW>;
/// 6×6 matrix.
pub type Mat6 = SMatrix<Real, 6, 6>;

/// `(i, j)` of each basis function, in row-major order of the upper triangle.
pub const PAIRS: [(usize, usize); NW] = {
    let mut out = [(0usize, 0usize); NW];
    let mut k = 0;
    let mut i = 0;
    while i < 6 {
        let mut j = i;
        while j < 6 {
            out[k] = (i, j);
            k += 1;
            j += 1;
        }
        i += 1;
    }
    out
};

// The step's functions below walk the upper triangle with nested loops in the
// order of `PAIRS` instead of looking the pairs up: the loop bounds give
// `i, j < 6`, so the compiler drops the bounds checks and the controller step
// keeps no panic path (docs/firmware.md; docs/decisions.md, decision 88).

/// `f(i, j)` for the pairs of [`PAIRS`], in its order.
#[inline(always)]
fn upper_triangle(mut f: impl FnMut(usize, usize) -> Real) -> Weights {
    let mut out = Weights::zeros();
    let mut slots = out.iter_mut();
    for i in 0..6 {
        for j in i..6 {
            if let Some(slot) = slots.next() {
                *slot = f(i, j);
            }
        }
    }
    out
}

/// `ψ(e)`.
#[inline]
pub fn psi(e: &State) -> Weights {
    let e = <[Real; 6]>::from(*e);
    upper_triangle(|i, j| e[i] * e[j])
}

/// `∇ψ(e) v`: the directional derivative of ψ at `e` along `v`.
#[inline]
pub fn grad_psi_times(e: &State, v: &State) -> Weights {
    let (e, v) = (<[Real; 6]>::from(*e), <[Real; 6]>::from(*v));
    upper_triangle(|i, j| e[i] * v[j] + e[j] * v[i])
}

/// `∇ψ(e)ᵀ W = ∂(Wᵀψ)/∂e = 2 P(W) e`.
#[inline]
pub fn grad_psi_t_times(e: &State, w: &Weights) -> State {
    let e = <[Real; 6]>::from(*e);
    let mut g = [0.0; 6];
    let mut weights = w.iter();
    for i in 0..6 {
        for j in i..6 {
            let wk = weights.next().copied().unwrap_or(0.0);
            if i == j {
                g[i] += 2.0 * wk * e[i];
            } else {
                g[i] += wk * e[j];
                g[j] += wk * e[i];
            }
        }
    }
    State::from(g)
}

/// `P(W)`, symmetric.
pub fn weights_to_P(w: &Weights) -> Mat6 {
    let mut P = Mat6::zeros();
    for (k, &(i, j)) in PAIRS.iter().enumerate() {
        if i == j {
            P[(i, i)] = w[k];
        } else {
            P[(i, j)] = 0.5 * w[k];
            P[(j, i)] = 0.5 * w[k];
        }
    }
    P
}

/// Weights of `eᵀ P e` for a symmetric `P`.
pub fn P_to_weights(P: &Mat6) -> Weights {
    Weights::from_fn(|k, _| {
        let (i, j) = PAIRS[k];
        if i == j {
            P[(i, i)]
        } else {
            P[(i, j)] + P[(j, i)]
        }
    })
}
