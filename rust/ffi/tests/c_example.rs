//! `examples/c/closed_loop.c`, compiled with the system C compiler against the
//! static library and run: its torque-stream hash must equal the same loop run
//! in Rust through the core directly (gains set on the core's spec fields, not
//! by name), so the C path adds nothing and loses nothing.
//!
//! Skipped, saying so, when no C compiler (`$CC` or `cc`) is found.

use std::path::{Path, PathBuf};
use std::process::Command;

use fmwr_core::controller::{Controller, ControllerSpec, Kind};
use fmwr_core::reference::Reference;
use fmwr_core::wheel_ground::WheelGround;
use fmwr_core::{Exo, Plant, PlantConfig, RobotParams, State, Wheels};

/// Steps the test runs (the example's default is 5000).
const STEPS: usize = 3000;

/// FNV-1a over each double's bits, least significant byte first (as in the C example).
fn fnv1a(mut h: u64, v: &[f64]) -> u64 {
    for x in v {
        for byte in x.to_bits().to_le_bytes() {
            h ^= u64::from(byte);
            h = h.wrapping_mul(0x100_0000_01b3);
        }
    }
    h
}

/// The example's loop in Rust on the core: rise_ac with ks = 120, beta1 = 8 (or
/// Table 1 when `table1`), 1 ms steps, cases' wheel–ground model, COM (0.15, 0.15) m, ρ0 = 0.1.
fn rust_loop(steps: usize, table1: bool) -> u64 {
    let params = RobotParams::default();
    let mut spec = ControllerSpec::new(Kind::RiseAc);
    if !table1 {
        spec.rise.ks = 120.0;
        spec.rise.beta1 = 8.0;
    }
    let dt = 1e-3;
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
    let mut h = 0xcbf2_9ce4_8422_2325;
    for k in 0..steps {
        let t = k as f64 * dt;
        let info = ctrl.step(t, &x);
        h = fnv1a(h, info.tau.as_slice());
        x = plant.step(&x, &info.tau, &Wheels::zeros(), [&exo, &exo, &exo], dt);
    }
    let last = ctrl.step(steps as f64 * dt, &x);
    fnv1a(h, last.tau.as_slice())
}

fn c_compiler(var: &str, default: &str) -> Option<String> {
    let cc = std::env::var(var).unwrap_or_else(|_| default.to_owned());
    let found = Command::new(&cc)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    found.then_some(cc)
}

/// A library file cargo built with the rlib this test links (`libfmwr_ffi.a`,
/// `libfmwr_ffi.so`): in `deps/` next to the test binary (`cargo test`), or
/// uplifted to `target/<profile>/` (`cargo build`).
fn built_lib(file: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test binary path");
    let deps = exe.parent().expect("deps dir");
    let candidates = [
        deps.join(file),
        deps.parent().expect("profile dir").join(file),
    ];
    candidates
        .iter()
        .find(|p| p.is_file())
        .cloned()
        .unwrap_or_else(|| panic!("{file} not found in {candidates:?}"))
}

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// How the example is linked.
#[derive(Clone, Copy, PartialEq)]
enum Link {
    Static,
    Shared,
}

fn compile_example(cc: &str, link: Link) -> PathBuf {
    let name = match link {
        Link::Static => "closed_loop",
        Link::Shared => "closed_loop_shared",
    };
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let root = repo_root();
    let mut cmd = Command::new(cc);
    cmd.args([
        "-std=c99",
        "-pedantic",
        "-Wall",
        "-Wextra",
        "-Werror",
        "-O2",
        "-I",
    ])
    .arg(root.join("rust/ffi/include"))
    .arg(root.join("examples/c/closed_loop.c"));
    match link {
        Link::Static => {
            cmd.arg(built_lib("libfmwr_ffi.a"));
        }
        Link::Shared => {
            let dir = built_lib(SHARED).parent().expect("lib dir").to_owned();
            cmd.arg(format!("-L{}", dir.display()))
                .arg("-lfmwr_ffi")
                .arg(format!("-Wl,-rpath,{}", dir.display()));
        }
    }
    // the static library's system dependencies (`--print native-static-libs`)
    let status = cmd
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(&out)
        .status()
        .expect("the C compiler runs");
    assert!(
        status.success(),
        "compiling examples/c/closed_loop.c ({name}) failed"
    );
    out
}

#[cfg(target_os = "macos")]
const SHARED: &str = "libfmwr_ffi.dylib";
#[cfg(not(target_os = "macos"))]
const SHARED: &str = "libfmwr_ffi.so";

/// Run the example; its stdout.
fn run_example(exe: &Path) -> String {
    let run = Command::new(exe)
        .arg(STEPS.to_string())
        .output()
        .expect("the example runs");
    let stdout = String::from_utf8_lossy(&run.stdout).into_owned();
    assert!(
        run.status.success(),
        "{} failed: {stdout}{}",
        exe.display(),
        String::from_utf8_lossy(&run.stderr)
    );
    stdout
}

#[cfg(unix)]
#[test]
fn c_example_reproduces_the_rust_loop_bit_for_bit() {
    let Some(cc) = c_compiler("CC", "cc") else {
        eprintln!("SKIPPED: no C compiler (cc or $CC) found; the C example was not built or run");
        return;
    };
    let stdout = run_example(&compile_example(&cc, Link::Static));

    let hash_line = stdout
        .lines()
        .find_map(|l| l.strip_prefix("torque hash fnv1a64="))
        .unwrap_or_else(|| panic!("no hash line in:\n{stdout}"));
    let c_hash = u64::from_str_radix(hash_line.trim(), 16).expect("a hex hash");
    let rust_hash = rust_loop(STEPS, false);
    assert_eq!(
        c_hash, rust_hash,
        "C through the ABI gave {c_hash:016x}, Rust through the core {rust_hash:016x}"
    );
    // The gains set by name reached the controller: Table 1 gains give another stream.
    assert_ne!(c_hash, rust_loop(STEPS, true));

    // The gain list is the core's table, and the gain set by name reads back.
    let keys: Vec<&str> = Kind::RiseAc.gain_keys().collect();
    assert!(
        stdout.contains(&format!("rise_ac gains: {}\n", keys.join(" "))),
        "{stdout}"
    );
    assert!(stdout.contains("\nks = 120\n"), "{stdout}");
    // The refused gain names the parameter and its range, in the core's words.
    assert!(
        stdout.contains(
            "set_gain(\"ks\", -1): FMWR_STATUS_INVALID_PARAMETER: ks must be finite and >= 0 (got -1)"
        ),
        "{stdout}"
    );
    // After 3 s the loop tracks: the reported position error is small.
    let err: f64 = stdout
        .lines()
        .find_map(|l| l.strip_prefix("final position error "))
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no error line in:\n{stdout}"));
    assert!(err < 0.01, "final position error {err} m");

    // Linked against the shared library instead: the same output, line for line.
    let shared = run_example(&compile_example(&cc, Link::Shared));
    assert_eq!(shared, stdout);
}

#[cfg(unix)]
#[test]
fn header_compiles_as_cpp() {
    let Some(cxx) = c_compiler("CXX", "c++") else {
        eprintln!(
            "SKIPPED: no C++ compiler (c++ or $CXX) found; the header was not checked as C++"
        );
        return;
    };
    let src = Path::new(env!("CARGO_TARGET_TMPDIR")).join("header_check.cpp");
    std::fs::write(
        &src,
        "#include \"fmwr.h\"\nint main() { return fmwr_controller_kind_count() > 0 ? 0 : 1; }\n",
    )
    .expect("writable tmp dir");
    let status = Command::new(&cxx)
        .args([
            "-std=c++11",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-fsyntax-only",
            "-I",
        ])
        .arg(repo_root().join("rust/ffi/include"))
        .arg(&src)
        .status()
        .expect("the C++ compiler runs");
    assert!(status.success(), "fmwr.h does not compile as C++11");
}
