//! Case 1 and Case 2 of the paper for every controller, metrics to stdout.
//! `cargo run --release --example cases`
use fmwr_core::controller::{ControllerSpec, Kind};
use fmwr_core::sim::{presets, run};
use fmwr_core::RobotParams;

fn main() {
    let p = RobotParams::default();
    for (name, scn) in [("case1", presets::case1()), ("case2", presets::case2())] {
        for kind in Kind::ALL {
            let spec = ControllerSpec::new(kind);
            let mut c = spec.build(scn.reference, &p, scn.dt).unwrap();
            let t0 = std::time::Instant::now();
            let out = run(&scn, &mut c, spec.ideal_weights(&p).unwrap(), false);
            let el = t0.elapsed();
            match out {
                Ok(o) => {
                    let m = o.metrics;
                    println!(
                        "{name} {:16} rmse {:.4} {:.4} {:.4} steady {:.5} {:.5} {:.5} effort {:7.1} peak {:6.2} settle {:5.2} Wc_err {:.3} Wa_err {:.3} [{:.1} ms]",
                        kind.name(), m.rmse[0], m.rmse[1], m.rmse[2], m.rmse_steady[0], m.rmse_steady[1], m.rmse_steady[2],
                        m.effort, m.peak_torque, m.weight_settle_time, m.critic_error, m.actor_error, el.as_secs_f64() * 1e3
                    );
                }
                Err(e) => println!("{name} {:16} ERROR {e}", kind.name()),
            }
        }
    }
}
