#!/usr/bin/env bash
# Sets up and runs every test: formatting, lints, Rust tests, the no_std build,
# the Python package (built from source by maturin) with pytest and the stub check.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
# Each section prints when it starts (seconds since the start); the last line sums up.
START=$SECONDS
section() { echo "== $* [at $((SECONDS - START)) s]"; }

section "installing the package and test dependencies"
"$PY" -m pip install --quiet --upgrade pip >/dev/null 2>&1 || true
"$PY" -m pip install --quiet "maturin>=1.5,<2"
"$PY" -m pip install --quiet -e ".[test]"

section "ruff (Python lints)"
"$PY" -m ruff check python/fmwr tests/python
section "mypy --strict (Python types)"
"$PY" -m mypy --strict python/fmwr
section "cargo fmt --check"
cargo fmt --all -- --check
section "cargo clippy -D warnings"
cargo clippy --workspace --all-targets -- -D warnings
section "cargo test"
cargo test --workspace --release
section "C API: header in sync with cbindgen, C example built with cc and checked against Rust"
# --workspace keeps the features of the run above, so nothing is rebuilt.
if command -v "${CC:-cc}" >/dev/null 2>&1; then
  cargo test --workspace --release --test header --test c_example
else
  echo "no C compiler (${CC:-cc}) found: the C example is NOT built or run (the header check still runs)"
  cargo test --workspace --release --test header
fi
section "f32 against f64: Case 1 and Case 2 for every controller (scripts/precision.sh)"
bash scripts/precision.sh

section "firmware: the core on a Cortex-M4F under QEMU, hashes equal to the host twin (scripts/firmware.sh)"
# Installs the Rust target and QEMU when missing and it can; otherwise prints
# "SKIPPED: <reason>" and exits 77, and the rest of the suite still runs.
fw_status=0
bash scripts/firmware.sh --setup || fw_status=$?
if [ "$fw_status" = 77 ]; then
  echo "firmware check skipped (reason above); the other checks run"
elif [ "$fw_status" != 0 ]; then
  exit "$fw_status"
fi
section "no_std build of the core"
cargo build -p fmwr-core --no-default-features --release
section "stub check"
"$PY" -m mypy.stubtest fmwr._fmwr --allowlist scripts/stubtest-allowlist.txt
section "pytest"
# pytest-xdist: one worker per core (the tests share no files and no ports).
"$PY" -m pytest -q -n auto tests/python

# The oldest Rust and Python the README promises: their claims agree, every target of
# the workspace compiles with that Rust, pytest passes on that Python (each skipped, saying so,
# when the toolchain or interpreter cannot be had). See docs/versions.md.
section "oldest supported Rust and Python (scripts/versions.sh)"
PYTHON="$PY" bash scripts/versions.sh
section "all passed"
