//! What the controller sees (docs/decisions.md, decision 70): the plant's state
//! measured at each control step, with an optional encoder quantisation of the pose,
//! seeded Gaussian noise per channel and a delay of whole control steps.
//!
//! At control step j the sensors sample the true state `x_j` as
//! `y_j = [Q(q_j) + n_q; q̇_j + n_q̇]` (`Q` rounds each pose channel to its `quantum`,
//! `n ~ N(0, σ²)` per channel from stream [`STREAM_SENSOR`] of the run's seed, six
//! draws a sample whenever any σ is non-zero), and the controller is given
//! `y_{j − delay}` (`y_0` until `delay` samples exist). The defaults measure the
//! exact state, at once: the controller sees `x_j` bit for bit.

use crate::math::Real;

use crate::dynamics::State;
use crate::error::{non_negative, Error};
use crate::rng::{derive_seed, Rng, STREAM_SENSOR};

/// Most control steps of measurement delay.
pub const MAX_DELAY: usize = 32;

/// The sensors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensor {
    /// noise std of `x, y` (m) and `φ` (rad)
    pub noise_q: [Real; 3],
    /// noise std of `ẋ, ẏ` (m/s) and `φ̇` (rad/s)
    pub noise_qd: [Real; 3],
    /// measurement delay (whole control steps)
    pub delay: usize,
    /// encoder quantisation of `x, y` (m) and `φ` (rad); 0: none
    pub quantum: [Real; 3],
}

crate::fields!(Sensor, "sensor" {
    "noise_q" => noise_q,
    "noise_qd" => noise_qd,
    "delay" => delay [max 32],
    "quantum" => quantum,
});

impl Default for Sensor {
    /// [`Sensor::exact`].
    fn default() -> Self {
        Self::exact()
    }
}

impl Sensor {
    /// The exact state, at once (the paper's).
    pub const fn exact() -> Self {
        Self {
            noise_q: [0.0; 3],
            noise_qd: [0.0; 3],
            delay: 0,
            quantum: [0.0; 3],
        }
    }

    /// Range checks.
    pub fn validate(&self) -> Result<(), Error> {
        for v in self.noise_q {
            non_negative("noise_q", v)?;
        }
        for v in self.noise_qd {
            non_negative("noise_qd", v)?;
        }
        for v in self.quantum {
            non_negative("quantum", v)?;
        }
        if self.delay > MAX_DELAY {
            return Err(Error::InvalidParameter {
                name: "delay",
                value: self.delay as Real,
                expected: "an integer in [0, 32] (control steps)",
            });
        }
        Ok(())
    }

    /// Gives the exact state at once.
    #[inline]
    pub fn is_exact(&self) -> bool {
        *self == Self::exact()
    }

    fn noisy(&self) -> bool {
        self.noise_q
            .iter()
            .chain(self.noise_qd.iter())
            .any(|s| *s > 0.0)
    }
}

/// The sensors' running state: the noise stream and the delay line (heap-free).
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    sensor: Sensor,
    rng: Rng,
    line: [State; MAX_DELAY + 1],
    /// samples taken so far
    n: usize,
}

impl Measurement {
    /// For `sensor` (validated), its noise seeded from `seed`.
    pub fn new(sensor: &Sensor, seed: u64) -> Result<Self, Error> {
        sensor.validate()?;
        Ok(Self {
            sensor: *sensor,
            rng: Rng::new(derive_seed(seed, STREAM_SENSOR)),
            line: [State::zeros(); MAX_DELAY + 1],
            n: 0,
        })
    }

    /// Sample the true state `x` and return what the controller sees now.
    pub fn measure(&mut self, x: &State) -> State {
        let s = &self.sensor;
        let mut y = *x;
        for i in 0..3 {
            let qi = s.quantum[i];
            if qi > 0.0 {
                y[i] = crate::math::round(y[i] / qi) * qi;
            }
        }
        if s.noisy() {
            for i in 0..3 {
                y[i] += self.rng.normal() * s.noise_q[i];
            }
            for i in 0..3 {
                y[i + 3] += self.rng.normal() * s.noise_qd[i];
            }
        }
        let len = MAX_DELAY + 1;
        self.line[self.n % len] = y;
        self.n += 1;
        let back = s.delay.min(self.n - 1);
        self.line[(self.n - 1 - back) % len]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_sensor_is_the_identity() {
        let mut m = Measurement::new(&Sensor::exact(), 7).unwrap();
        let x = State::new(0.1, -2.0, 3.0, 1e-300, 5.0, -6.0);
        assert_eq!(m.measure(&x), x);
    }

    #[test]
    fn delay_returns_the_sample_d_steps_back() {
        let s = Sensor {
            delay: 2,
            ..Sensor::exact()
        };
        let mut m = Measurement::new(&s, 0).unwrap();
        let xs: Vec<State> = (0..50).map(|k| State::repeat(k as Real)).collect();
        for (k, x) in xs.iter().enumerate() {
            let y = m.measure(x);
            assert_eq!(y, xs[k.saturating_sub(2)]);
        }
    }

    #[test]
    fn quantum_rounds_the_pose_only() {
        let s = Sensor {
            quantum: [0.01, 0.01, 0.001],
            ..Sensor::exact()
        };
        let mut m = Measurement::new(&s, 0).unwrap();
        let y = m.measure(&State::new(0.1234, -0.0051, 1.00049, 0.1234, 0.0, 0.0));
        assert!((y[0] - 0.12).abs() < 1e-15 && (y[1] + 0.01).abs() < 1e-15);
        assert!((y[2] - 1.0).abs() < 1e-15);
        assert_eq!(y[3], 0.1234);
    }

    #[test]
    fn noise_has_the_std_of_its_channel() {
        let s = Sensor {
            noise_q: [1e-3, 0.0, 2e-3],
            noise_qd: [0.0, 0.5, 0.0],
            ..Sensor::exact()
        };
        let mut m = Measurement::new(&s, 3).unwrap();
        let n = 20_000;
        let mut sq = [0.0; 6];
        for _ in 0..n {
            let y = m.measure(&State::zeros());
            for i in 0..6 {
                sq[i] += y[i] * y[i];
            }
        }
        let std: Vec<Real> = sq.iter().map(|s| (s / n as Real).sqrt()).collect();
        let want = [1e-3, 0.0, 2e-3, 0.0, 0.5, 0.0];
        for i in 0..6 {
            assert!(
                (std[i] - want[i]).abs() <= 0.03 * want[i],
                "{i}: {}",
                std[i]
            );
        }
        // Seeded: the same seed gives the same draws.
        let mut a = Measurement::new(&s, 3).unwrap();
        let mut b = Measurement::new(&s, 3).unwrap();
        assert_eq!(a.measure(&State::zeros()), b.measure(&State::zeros()));
    }
}
