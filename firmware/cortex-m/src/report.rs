//! Semihosting output and exit.

use cortex_m_semihosting::debug;

/// Print a line on the host's stdout.
#[macro_export]
macro_rules! say {
    ($($t:tt)*) => { cortex_m_semihosting::hprintln!($($t)*) };
}

/// Print `prefix`, `value` as 16 hexadecimal digits and a newline, without
/// `core::fmt` (the controller-only binary's size is a budget; formatting would be
/// most of it).
pub fn hex_line(prefix: &[u8], value: u64) {
    let mut digits = [0u8; 17];
    for (i, d) in digits[..16].iter_mut().enumerate() {
        let nibble = ((value >> (60 - 4 * i)) & 0xf) as u8;
        *d = if nibble < 10 {
            b'0' + nibble
        } else {
            b'a' + nibble - 10
        };
    }
    digits[16] = b'\n';
    if let Ok(mut out) = cortex_m_semihosting::hio::hstdout() {
        let _ = out.write_all(prefix);
        let _ = out.write_all(&digits);
    }
}

/// Leave QEMU with success.
pub fn exit_ok() -> ! {
    debug::exit(debug::EXIT_SUCCESS);
    #[allow(clippy::empty_loop)]
    loop {}
}

/// Leave QEMU with failure.
pub fn exit_fail() -> ! {
    debug::exit(debug::EXIT_FAILURE);
    #[allow(clippy::empty_loop)]
    loop {}
}

/// The panic handler of every binary: say so and exit with failure. Its message
/// is fixed, so that the `core::fmt` machinery of the panic payload is not
/// linked into the size-measured binaries; what panicked is found with
/// `gdb` on the ELF, not read from the output.
#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! {
    if let Ok(mut out) = cortex_m_semihosting::hio::hstdout() {
        let _ = out.write_all(b"PANIC (the firmware reached a panic path)\n");
    }
    exit_fail()
}

/// A fault (bad address, stack overflow into `.bss`, an FPU instruction with the
/// FPU off) would otherwise spin in cortex-m-rt's default handler until the
/// runner's timeout: say where it happened and exit with failure.
#[cortex_m_rt::exception]
unsafe fn HardFault(frame: &cortex_m_rt::ExceptionFrame) -> ! {
    // `hex_line`, not `say!`: the handler is in every binary, and `core::fmt` would
    // then be in the controller-only one too.
    hex_line(b"HARDFAULT pc=", u64::from(frame.pc()));
    hex_line(b"HARDFAULT lr=", u64::from(frame.lr()));
    exit_fail()
}
