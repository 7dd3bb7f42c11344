//! Case 1 and Case 2 of the paper for every controller, metrics to stdout.
//! `cargo run --release --example cases`
use fmwr_core::controller::{ControllerSpec, Kind};
use fmwr_core::profile::{Signal, Sine};
use fmwr_core::reference::Reference;
use fmwr_core::sim::{run, Scenario};
use fmwr_core::wheel_ground::WheelGround;
use fmwr_core::{PlantConfig, RobotParams, State, Wheels};
use std::f64::consts::FRAC_PI_2;

fn s(amp: f64, omega: f64, cos: bool) -> Sine {
    Sine {
        amp,
        omega,
        phase: if cos { FRAC_PI_2 } else { 0.0 },
    }
}

fn main() {
    let p = RobotParams::default();
    let plant = PlantConfig {
        params: p,
        wheel_ground: WheelGround::default_cases(),
        com_dynamics: true,
    };
    let slip = Signal::sines("slip", 0.1, &[s(0.05, 0.5, false)]).unwrap();
    let case1 = Scenario {
        plant,
        reference: Reference::default(),
        x0: State::new(1.5, 1.5, 1.4, 0.0, 0.0, 0.0),
        com: [Signal::constant(0.15), Signal::constant(0.15)],
        mass: Signal::constant(12.0),
        slip,
        noise_std: 0.0,
        tau_ext: Wheels::zeros(),
        duration: 50.0,
        dt: 1e-3,
        seed: 0,
    };
    let cx = Signal::sines(
        "com_x",
        0.0,
        &[
            s(0.05, 0.8, false),
            s(0.025, 1.5, true),
            s(0.03, 2.5, false),
        ],
    )
    .unwrap();
    let cy = Signal::sines(
        "com_y",
        0.0,
        &[
            s(0.03, 0.3, false),
            s(0.06, 1.2, true),
            s(0.05, 2.8, false),
            s(0.02, 3.5, true),
        ],
    )
    .unwrap();
    let case2 = Scenario {
        com: [cx, cy],
        mass: Signal::sines("mass", 12.0, &[s(3.0, 0.5, false)]).unwrap(),
        noise_std: 1.5,
        ..case1
    };
    for (name, scn) in [("case1", case1), ("case2", case2)] {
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
