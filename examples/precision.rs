//! Case 1 and Case 2 of the paper for every controller (and the actor–critic's
//! learning mode), in the precision the core was built with: one `precision`
//! line each with the steady RMSE, the effort and the weights' distance to `W*`.
//! `scripts/precision.sh` runs it in `f64` and in `f32` (the core's `f32`
//! feature) and compares the two.
//!
//! Case 1 is also run a second way, `case1_f32_state`: the same closed loop with
//! the simulated plant's state rounded to `f32` after every step, in whatever
//! precision the core has (docs/decisions.md, decision 97). In `f32` the rounding
//! changes nothing, and the line must equal `case1`'s bit for bit (checked here:
//! the loop is `sim::run`'s). In `f64` it is what an `f32` build's plant cannot
//! avoid: a heading of 12–26 rad held in `f32` loses 2.7·10⁻⁷ rad per step, always
//! the same sign, a drift the controllers then track. Comparing `f32` with it isolates what the
//! `f32` core itself changes.
//!
//! ```text
//! cargo run --release --example precision                        # f64
//! cargo run --release -p fmwr-core --features f32 --example precision
//! ```
use fmwr_core::basis::Weights;
use fmwr_core::controller::{Controller, ControllerSpec, Kind, LearningMode, StepInfo};
use fmwr_core::math::{wide, Real, SINGLE_PRECISION};
use fmwr_core::metrics::{Metrics, MetricsAccumulator};
use fmwr_core::plant::Exo;
use fmwr_core::profile::Grid;
use fmwr_core::sim::{presets, run, Scenario};
use fmwr_core::{Plant, RobotParams, State, Vec2, Wheels};

/// `sim::run`'s closed loop for a scenario without noise, actuator, sensor or
/// drive (Case 1), with `store` applied to the plant's state after every step.
fn run_storing(
    scn: &Scenario<'_>,
    ctrl: &mut impl Controller,
    w_star: Option<Weights>,
    store: impl Fn(State) -> State,
) -> Result<Metrics, fmwr_core::Error> {
    assert!(scn.noise_std == 0.0 && scn.actuator.is_ideal() && scn.sensor.is_exact());
    let plant = Plant::new(scn.plant)?;
    let profiles = [&scn.com[0], &scn.com[1], &scn.mass, &scn.slip];
    let h = 0.5 * scn.dt;
    let mut grids = profiles.map(|s| Grid::new(s, h));
    // The scenario's exogenous inputs on the half-step grid, as its plant reads them.
    let mut next_exo = || {
        let [cx, cy, mb, rho] = [0, 1, 2, 3].map(|i| grids[i].next_value(profiles[i]));
        Exo {
            c: Vec2::new(cx.v, cy.v),
            cd: Vec2::new(cx.d, cy.d),
            cdd: Vec2::new(cx.dd, cy.dd),
            mb: mb.v,
            rho0: rho.v,
        }
    };
    ctrl.reset();
    let n = scn.steps();
    let mut acc = MetricsAccumulator::new(n, scn.dt, w_star, ctrl.weights().is_some());
    let (mut x, mut exo, mut last) = (scn.x0, next_exo(), StepInfo::default());
    for k in 0..=n {
        let t = k as f64 * wide(scn.dt);
        let info = ctrl.step_with_reference(t, &x, &scn.reference_at(t));
        acc.push(t, &info, ctrl.weights());
        if k == n {
            last = info;
            break;
        }
        let (half, end) = (next_exo(), next_exo());
        x = store(plant.step(&x, &info.tau, &Wheels::zeros(), [&exo, &half, &end], scn.dt));
        exo = end;
    }
    Ok(acc.finish_with_last(Some(&last)))
}

/// The plant's state as an `f32` build holds it.
fn in_f32(x: State) -> State {
    x.map(|v| v as f32 as Real)
}

fn line(precision: &str, case: &str, label: &str, m: &Metrics) {
    println!(
        "precision {precision} {case} {label} rmse_steady_x={:e} rmse_steady_y={:e} rmse_steady_phi={:e} effort={:e} critic_error={:e} actor_error={:e}",
        m.rmse_steady[0], m.rmse_steady[1], m.rmse_steady[2], m.effort, m.critic_error, m.actor_error
    );
}

fn main() -> Result<(), fmwr_core::Error> {
    let p = RobotParams::default();
    let precision = if SINGLE_PRECISION { "f32" } else { "f64" };
    for (name, scn) in [("case1", presets::case1()), ("case2", presets::case2())] {
        let mut specs: Vec<(String, ControllerSpec)> = Kind::ALL
            .iter()
            .map(|k| (k.name().to_string(), ControllerSpec::new(*k)))
            .collect();
        specs.push((
            "rise_ac_learning".into(),
            ControllerSpec::with_learning(Kind::RiseAc, LearningMode::Extrapolated)?,
        ));
        for (label, spec) in specs {
            let mut c = spec.build(scn.reference, &p, scn.dt)?;
            let w_star = spec.ideal_weights(&p)?;
            // Some controllers leave the envelope with the paper's gains (docs/results.md):
            // both precisions must then say so.
            let m = match run(&scn, &mut c, w_star, false) {
                Ok(out) => out.metrics,
                Err(e) => {
                    println!("precision {precision} {name} {label} error={e}");
                    continue;
                }
            };
            line(precision, name, &label, &m);
            if name == "case1" {
                let same = run_storing(&scn, &mut c, w_star, |x| x)?;
                let bits = |m: &Metrics| {
                    let v = [
                        m.rmse_steady[0],
                        m.rmse_steady[1],
                        m.rmse_steady[2],
                        m.effort,
                    ];
                    v.map(|x| wide(x).to_bits())
                };
                assert_eq!(
                    bits(&same),
                    bits(&m),
                    "{label}: the storing loop is not sim::run's"
                );
                line(
                    precision,
                    "case1_f32_state",
                    &label,
                    &run_storing(&scn, &mut c, w_star, in_f32)?,
                );
            }
        }
    }
    Ok(())
}
