//! fmwr's conventions beside those of ROS mobile bases (docs/stepping.md has the table).
//!
//! * Frames: fmwr's inertial frame and body frame are REP 103's `odom` and `base_link`
//!   (x forward, y left, z up, yaw counter-clockwise); the state `[x, y, φ, ẋ, ẏ, φ̇]`
//!   holds the *inertial* velocity, a ROS twist the *body* velocity `R(φ)ᵀ [ẋ, ẏ]`, `φ̇`
//!   (converted by the Python package's `fmwr.conventions`).
//! * Wheels: fmwr numbers them 1 = front-right, 2 = rear-right, 3 = rear-left,
//!   4 = front-left (the positions of [`WHEEL_SX`], [`WHEEL_SY`]), and a positive
//!   torque or speed of a right wheel drives the robot *backward* (they are mirrored:
//!   θ̇ = Bᵀq̇). ROS (`mecanum_drive_controller` and most drivers) signs every wheel
//!   positive forward and orders them front-left, front-right, rear-left, rear-right
//!   ([`ROS_ORDER`]); `mecanum_drive_controller` addresses them by joint name and
//!   stores them internally as front-left, front-right, rear-right, rear-left
//!   ([`MECANUM_DRIVE_CONTROLLER_ORDER`]).
//!
//! A torque and the speed of the same wheel convert alike (the sign and the order
//! preserve the power `τ·θ̇`).

use crate::math::Real;

use crate::dynamics::{generalised_force, wheel_speeds, State, Vec3, Wheels, WHEEL_SX, WHEEL_SY};
use crate::params::RobotParams;

/// The sign that makes a positive spin of fmwr's wheel `i` drive the robot forward:
/// `-1` for the right wheels (`y = −b`), `+1` for the left ones.
pub const FORWARD_SIGN: [Real; 4] = WHEEL_SY;

/// Position name of fmwr's wheel `i` (0-based), from its signs in [`WHEEL_SX`], [`WHEEL_SY`].
pub const fn wheel_name(i: usize) -> &'static str {
    match (WHEEL_SX[i] > 0.0, WHEEL_SY[i] > 0.0) {
        (true, true) => "front_left",
        (true, false) => "front_right",
        (false, true) => "rear_left",
        (false, false) => "rear_right",
    }
}

/// fmwr's wheel order by position name.
pub const FMWR_ORDER: [&str; 4] = [wheel_name(0), wheel_name(1), wheel_name(2), wheel_name(3)];

/// The ROS order (front-left, front-right, rear-left, rear-right).
pub const ROS_ORDER: [&str; 4] = ["front_left", "front_right", "rear_left", "rear_right"];

/// `mecanum_drive_controller`'s internal wheel index order (front-left, front-right,
/// rear-right, rear-left); its parameters name each wheel's joint.
pub const MECANUM_DRIVE_CONTROLLER_ORDER: [&str; 4] =
    ["front_left", "front_right", "rear_right", "rear_left"];

/// For each position of `order`, the fmwr wheel index (0-based) at that position.
/// `None` if `order` is not a permutation of the four position names.
pub fn fmwr_index(order: &[&str; 4]) -> Option<[usize; 4]> {
    let mut out = [0usize; 4];
    for (slot, name) in out.iter_mut().zip(order) {
        *slot = FMWR_ORDER.iter().position(|n| n == name)?;
    }
    let mut seen = [false; 4];
    for &i in &out {
        if seen[i] {
            return None;
        }
        seen[i] = true;
    }
    Some(out)
}

/// fmwr wheel values (torques or speeds) in `order`, signed positive forward.
pub fn wheels_to(order: &[&str; 4], w: &Wheels) -> Option<Wheels> {
    let idx = fmwr_index(order)?;
    Some(Wheels::from_fn(|j, _| FORWARD_SIGN[idx[j]] * w[idx[j]]))
}

/// Values in `order`, signed positive forward, as fmwr's wheel values.
pub fn wheels_from(order: &[&str; 4], w: &Wheels) -> Option<Wheels> {
    let idx = fmwr_index(order)?;
    let mut out = Wheels::zeros();
    for (j, &i) in idx.iter().enumerate() {
        out[i] = FORWARD_SIGN[i] * w[j];
    }
    Some(out)
}

/// The wheel speeds `θ̇ = Bᵀ(φ) q̇` (rad/s, fmwr's order and signs) of the state `x`:
/// what the wheels' encoders read when they roll without slip.
pub fn wheel_speeds_of(params: &RobotParams, x: &State) -> Wheels {
    wheel_speeds(x[2], params.r, params.L(), &Vec3::new(x[3], x[4], x[5]))
}

/// The inertial velocity `(ẋ, ẏ, φ̇)` whose wheel speeds are `w` (fmwr's order and
/// signs) at heading `phi`: `q̇ = (B Bᵀ)⁻¹ B θ̇ = (r²/4) diag(1, 1, 1/L²) B θ̇` — the
/// odometry of rolling wheels (least squares when the four speeds disagree).
pub fn velocity_of_wheel_speeds(params: &RobotParams, phi: Real, w: &Wheels) -> Vec3 {
    let (r, l) = (params.r, params.L());
    let f = generalised_force(phi, r, l, w) * (r * r / 4.0);
    Vec3::new(f[0], f[1], f[2] / (l * l))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_orders_are_permutations_and_round_trip() {
        assert_eq!(
            FMWR_ORDER,
            ["front_right", "rear_right", "rear_left", "front_left"]
        );
        assert_eq!(fmwr_index(&ROS_ORDER), Some([3, 0, 2, 1]));
        assert_eq!(fmwr_index(&["front_left"; 4]), None);
        let w = Wheels::new(1.0, 2.0, 3.0, 4.0);
        for order in [ROS_ORDER, MECANUM_DRIVE_CONTROLLER_ORDER, FMWR_ORDER] {
            let there = wheels_to(&order, &w).unwrap();
            assert_eq!(wheels_from(&order, &there).unwrap(), w);
        }
    }

    #[test]
    fn odometry_inverts_the_wheel_speeds() {
        let p = RobotParams::default();
        let x = State::new(0.3, -0.2, 0.7, 0.4, -0.1, 0.25);
        let v = velocity_of_wheel_speeds(&p, x[2], &wheel_speeds_of(&p, &x));
        for i in 0..3 {
            assert!((v[i] - x[3 + i]).abs() < 1e-12);
        }
    }
}
