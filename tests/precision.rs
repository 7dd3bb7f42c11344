//! Written against `Real`, so it runs in either precision of the core:
//! `cargo test --release --test precision` (f64) and
//! `cargo test --release -p fmwr-core --features f32 --test precision`.

use fmwr_core::controller::{AcGains, ActorCritic, Nominal};
use fmwr_core::math::{wide, Real};
use fmwr_core::{RobotParams, State};

/// The paper mode's forgetting alone (e = 0, so ω = 0 and no rank-one term):
/// `Γ_k = Γ0 / (1 − Δt ηc β)^k`. Its per-step factor `1 + 8·10⁻⁸` is below half
/// an `f32` ulp; multiplied in directly it rounds to `1 + 5.96·10⁻⁸` (−25 %) or 1.
#[test]
fn paper_mode_forgetting_keeps_its_rate() {
    let gains = AcGains {
        eta_c: 0.08,
        beta: 1e-3,
        ..AcGains::default()
    };
    let dt: Real = 1e-3;
    let nominal = Nominal::new(&RobotParams::default(), gains.R).unwrap();
    let w_star = ActorCritic::ideal(&gains, &nominal);
    let mut ac = ActorCritic::new(gains, None, nominal, dt, w_star, w_star).unwrap();
    let steps = 20_000;
    for _ in 0..steps {
        ac.step(&State::zeros(), 0.0);
    }
    let kb = wide(dt) * wide(gains.eta_c) * wide(gains.beta);
    let want = wide(gains.Gamma0) * (1.0 - kb).powi(-steps);
    let got = wide(ac.Gamma()[(0, 0)]) * wide(ac.Gamma_scale());
    // The growth is 1.6e-3; its relative error must stay below 1e-3.
    let (grow_want, grow_got) = (
        want / wide(gains.Gamma0) - 1.0,
        got / wide(gains.Gamma0) - 1.0,
    );
    assert!(
        (grow_got - grow_want).abs() < 1e-3 * grow_want,
        "Γ grew by {grow_got:e}, the law by {grow_want:e}"
    );
}

/// The `f32` build's own sine and cosine against `f64`'s: at most 1.5·10⁻⁷ off (measured 7.5·10⁻⁸, below an ulp of 1) over
/// |x| ≤ 8192 (a few ulps of 1; the polynomials' 1-ulp error plus the reduction's,
/// which grows with |x|), and `libm`'s past that.
#[cfg(feature = "f32")]
#[test]
fn f32_sincos_is_accurate() {
    use fmwr_core::math::sincos_f32;
    let mut worst: (f64, f32) = (0.0, 0.0);
    let mut rng = fmwr_core::rng::Rng::new(3);
    let mut check = |x: f32| {
        let (s, c) = sincos_f32(x);
        let (s64, c64) = libm::sincos(f64::from(x));
        let err = (f64::from(s) - s64).abs().max((f64::from(c) - c64).abs());
        if err > worst.0 {
            worst = (err, x);
        }
    };
    for i in -20_000..=20_000 {
        check(i as f32 * 1e-4 * core::f32::consts::PI); // around 0, ±π/4, ±π/2, ±π …
    }
    for _ in 0..200_000 {
        check(rng.uniform_in(-8192.0, 8192.0));
    }
    assert!(worst.0 < 1.5e-7, "error {:e} at x = {}", worst.0, worst.1);
    let (s, c) = sincos_f32(1e6);
    assert_eq!((s, c), libm::sincosf(1e6));
    assert!(sincos_f32(f32::NAN).0.is_nan());
}
