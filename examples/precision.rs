//! Case 1 and Case 2 of the paper for every controller (and the actor–critic's
//! learning mode), in the precision the core was built with: one `precision`
//! line each with the steady RMSE, the effort and the weights' distance to `W*`.
//! `scripts/precision.sh` runs it in `f64` and in `f32` (the core's `f32`
//! feature) and compares the two.
//!
//! ```text
//! cargo run --release --example precision                        # f64
//! cargo run --release -p fmwr-core --features f32 --example precision
//! ```
use fmwr_core::controller::{ControllerSpec, Kind, LearningMode};
use fmwr_core::math::SINGLE_PRECISION;
use fmwr_core::sim::{presets, run};
use fmwr_core::RobotParams;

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
            // Some controllers leave the envelope with the paper's gains (docs/results.md):
            // both precisions must then say so.
            let m = match run(&scn, &mut c, spec.ideal_weights(&p)?, false) {
                Ok(out) => out.metrics,
                Err(e) => {
                    println!("precision {precision} {name} {label} error={e}");
                    continue;
                }
            };
            println!(
                "precision {precision} {name} {label} rmse_steady_x={:e} rmse_steady_y={:e} rmse_steady_phi={:e} effort={:e} critic_error={:e} actor_error={:e}",
                m.rmse_steady[0], m.rmse_steady[1], m.rmse_steady[2], m.effort, m.critic_error, m.actor_error
            );
        }
    }
    Ok(())
}
