//! The Rust side of the C example's `--bench`: the same closed loop
//! (examples/c/closed_loop.c: rise_ac, ks = 120, beta1 = 8, 1 ms steps against
//! the core's plant), states recorded, then the controller alone replayed from
//! its initial state, timed through the core directly and through the C entry
//! points called from Rust. Interleave it with the C binary to compare:
//!
//! ```text
//! cargo build --release -p fmwr-ffi --example step_cost
//! for i in 1 2 3; do ./closed_loop --bench 50000 | tail -1; target/release/examples/step_cost 50000; done
//! ```

use std::hint::black_box;
use std::time::Instant;

use fmwr_core::controller::{Controller, ControllerSpec, Kind};
use fmwr_core::reference::Reference;
use fmwr_core::wheel_ground::WheelGround;
use fmwr_core::{Exo, Plant, PlantConfig, RobotParams, State, Wheels};
use fmwr_ffi::controller::{fmwr_controller_new, fmwr_controller_step};
use fmwr_ffi::{fmwr_controller_config_default, FmwrGain, FmwrStatus};

fn main() {
    let steps: usize = std::env::args()
        .nth(1)
        .map_or(50_000, |s| s.parse().expect("steps: an integer"));
    let params = RobotParams::default();
    let dt = 1e-3;
    let mut spec = ControllerSpec::new(Kind::RiseAc);
    spec.rise.ks = 120.0;
    spec.rise.beta1 = 8.0;
    let mut ctrl = spec.build(Reference::default(), &params, dt).unwrap();
    let plant = Plant::new(PlantConfig {
        params,
        wheel_ground: WheelGround::default_cases(),
        com_dynamics: true,
        wheel_losses: Default::default(),
    })
    .unwrap();
    let mut exo = Exo::fixed_com(0.15, 0.15, params.mb);
    exo.rho0 = 0.1;
    let mut x = State::from_row_slice(&[1.2, -0.3, 1.0, 0.0, 0.0, 0.0]);
    let mut xs = Vec::with_capacity(steps);
    for k in 0..steps {
        xs.push(x);
        let info = ctrl.step(k as f64 * dt, &x);
        x = plant.step(&x, &info.tau, &Wheels::zeros(), [&exo, &exo, &exo], dt);
    }

    ctrl.reset();
    let start = Instant::now();
    let mut sink = 0.0;
    for (k, x) in xs.iter().enumerate() {
        sink += ctrl.step(k as f64 * dt, black_box(x)).tau[0];
    }
    let core_ns = start.elapsed().as_secs_f64() * 1e9 / steps as f64;

    let mut cfg = fmwr_controller_config_default();
    let gains = [
        FmwrGain {
            name: c"ks".as_ptr(),
            value: 120.0,
        },
        FmwrGain {
            name: c"beta1".as_ptr(),
            value: 8.0,
        },
    ];
    cfg.gains = gains.as_ptr();
    cfg.n_gains = gains.len();
    let mut h = std::ptr::null_mut();
    // SAFETY: valid config and out pointer.
    assert_eq!(unsafe { fmwr_controller_new(&cfg, &mut h) }, FmwrStatus::Ok);
    let mut tau = [0.0; 4];
    let start = Instant::now();
    let mut sink_ffi = 0.0;
    for (k, x) in xs.iter().enumerate() {
        // SAFETY: live handle, 6 readable and 4 writable doubles.
        let s = unsafe {
            fmwr_controller_step(h, k as f64 * dt, black_box(x.as_ptr()), tau.as_mut_ptr())
        };
        debug_assert_eq!(s, FmwrStatus::Ok);
        sink_ffi += tau[0];
    }
    let ffi_ns = start.elapsed().as_secs_f64() * 1e9 / steps as f64;
    assert_eq!(
        sink.to_bits(),
        sink_ffi.to_bits(),
        "the two paths gave different torques"
    );
    println!(
        "bench: controller step {core_ns:.1} ns (Rust, core directly), {ffi_ns:.1} ns (Rust through the ABI), {steps} steps; sink {sink}"
    );
    // SAFETY: live handle, destroyed once.
    unsafe { fmwr_ffi::controller::fmwr_controller_destroy(h) };
}
