//! The typed RISE-only controller (`ControllerSpec::build_rise_only`, decision 95)
//! is the catalogue's `rise_only` without the run-time policy: the same torques bit
//! for bit in a closed loop that saturates, the same refusals, and no other kind.

use fmwr_core::controller::{Controller, ControllerSpec, Kind};
use fmwr_core::error::Error;
use fmwr_core::fields::Value;
use fmwr_core::sim::{presets, ScenarioPlant};

#[test]
fn the_typed_rise_only_controller_gives_the_catalogues_torques_bit_for_bit() {
    let scn = presets::case2();
    let mut spec = ControllerSpec::new(Kind::RiseOnly);
    // A low limit so the anti-windup path (the cut fed back to the integral) runs too.
    spec.set("torque_limit", Value::Real(5.0)).unwrap();
    spec.set("ks", Value::Real(120.0)).unwrap();
    let p = scn.plant.params;
    let mut any = spec.build(scn.reference, &p, scn.dt).unwrap();
    let mut typed = spec.build_rise_only(scn.reference, &p, scn.dt).unwrap();
    let mut plant = ScenarioPlant::new(&scn).unwrap();
    let mut saturated = 0;
    for _ in 0..2_000 {
        let (t, x) = (plant.t(), *plant.x());
        let a = any.step(t, &x);
        let b = typed.step(t, &x);
        assert_eq!(a, b, "at t = {t}");
        saturated += usize::from(a.tau.iter().any(|v| v.abs() >= 5.0));
        plant.step(&a.tau).unwrap();
    }
    assert!(
        saturated > 0,
        "the limit never acted: the test misses the cut path"
    );
    assert!(typed.weights().is_none());
    typed.reset();
    any.reset();
    let x = *plant.x();
    assert_eq!(any.step(0.0, &x), typed.step(0.0, &x));
}

#[test]
fn the_typed_build_refuses_other_kinds_and_what_build_refuses() {
    let scn = presets::case2();
    let p = scn.plant.params;
    for kind in [Kind::RiseAc, Kind::RiseLqr, Kind::ComputedTorque] {
        let err = ControllerSpec::new(kind)
            .build_rise_only(scn.reference, &p, scn.dt)
            .unwrap_err();
        assert!(
            matches!(
                err,
                Error::NotApplicable {
                    name: "build_rise_only",
                    ..
                }
            ),
            "{kind:?}: {err}"
        );
    }
    // A gain out of range and a W* that is not finite are refused as `build` refuses them.
    let mut bad = ControllerSpec::new(Kind::RiseOnly);
    bad.rise.ks = -1.0;
    let mut no_w = ControllerSpec::new(Kind::RiseOnly);
    no_w.ac.gamma = 1e300;
    for spec in [bad, no_w] {
        let e1 = spec.build(scn.reference, &p, scn.dt).unwrap_err();
        let e2 = spec.build_rise_only(scn.reference, &p, scn.dt).unwrap_err();
        assert_eq!(e1.to_string(), e2.to_string());
    }
}
