//! The controller-only RISE firmware (docs/decisions.md, decision 96): what a
//! firmware team would flash. The RISE-only controller built typed
//! (`ControllerSpec::build_rise_only`), its step fed from a volatile state buffer
//! and writing a volatile torque buffer; no plant, no Case 2 profiles, no number
//! formatting. Its text is the RISE-only flash budget; its torque hash is the host
//! twin's (`hash <precision> rise_controller`).
#![no_std]
#![no_main]

use fmwr_firmware::loops::rise_controller_only;
use fmwr_firmware::report::{exit_fail, exit_ok, hex_line};

#[cortex_m_rt::entry]
fn main() -> ! {
    match rise_controller_only(&mut fmwr_firmware::StepRoot) {
        Ok(h) => {
            let prefix: &[u8] = if fmwr_core::math::SINGLE_PRECISION {
                b"hash f32 rise_controller tau="
            } else {
                b"hash f64 rise_controller tau="
            };
            hex_line(prefix, h);
            exit_ok()
        }
        Err(_) => exit_fail(),
    }
}
