#!/usr/bin/env bash
# f32 against f64 (docs/firmware.md, "f32 against f64"): Case 1 and Case 2 for
# every controller with the core in each precision (examples/precision.rs), then
# the paper mode's forgetting test in f32. Fails when a steady RMSE or the effort
# differ by more than 5 % (beyond the floors below), when one precision diverges
# and the other not, or when the learning mode's weights are not within 1e-3 of
# W* (relative) in f32.
#
# Case 1 is compared with the f64 core whose simulated plant stores its state in
# f32 (`case1_f32_state`, decision 97): a Case 1 run's heading grows to 26 rad,
# where f32 holds it to 1.9e-6 rad, and the plant's per-step increment of 5e-4
# rad rounds by -2.7e-7 rad step after step, a drift every controller then
# tracks. That is the simulated robot's, not the controller's; the f32 core must
# be within 5 % of f64 given it. How much it alone moves f64 is printed.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=target/precision
mkdir -p "$OUT"
cargo build --release --quiet --example precision
target/release/examples/precision >"$OUT/f64.txt"
cargo build --release --quiet -p fmwr-core --features f32 --example precision
target/release/examples/precision >"$OUT/f32.txt"
cargo test --release --quiet -p fmwr-core --features f32 --test precision
# The default build's example back in place.
cargo build --release --quiet --example precision
python3 - "$OUT/f64.txt" "$OUT/f32.txt" <<'PY'
import sys
# Floors under the 5 %: two f32 ulps of the quantities an error sample is the
# difference of (a position of 1-2 m: ulp 1.19e-7 m; a heading of 16-32 rad: ulp
# 1.9e-6 rad). A steady RMSE closer than that is below what an f32 error resolves.
FLOOR = {"rmse_steady_x": 2.4e-7, "rmse_steady_y": 2.4e-7, "rmse_steady_phi": 3.8e-6, "effort": 0.0}
TOL = 0.05
def load(p):
    rows = {}
    for line in open(p):
        f = line.split()
        if f[4].startswith("error="):
            rows[(f[2], f[3])] = {"error": " ".join(f[4:])[6:]}
        else:
            rows[(f[2], f[3])] = dict(kv.split("=", 1) for kv in f[4:])
    return rows
def worst(r64, r32, bad, key):
    """Largest relative difference above the floors; failures appended to bad."""
    w = 0.0
    for m, floor in FLOOR.items():
        x, y = float(r64[m]), float(r32[m])
        if abs(x - y) > TOL * max(abs(x), abs(y)) + floor:
            bad.append(f"{key}: {m} f64 {x:.4e} f32 {y:.4e}")
        elif abs(x - y) > floor:
            w = max(w, abs(x - y) / max(abs(x), abs(y)))
    return w
a, b = load(sys.argv[1]), load(sys.argv[2])
bad = []
for key, r64 in a.items():
    case, label = key
    if case == "case1_f32_state":
        continue
    r32 = b.get(key)
    if r32 is None or ("error" in r64) != ("error" in r32):
        bad.append(f"{key}: f64 {r64.get('error', 'ran')}, f32 {r32 and r32.get('error', 'ran')}")
        continue
    if "error" in r64:
        print(f"{case} {label}: both diverge (as in f64)")
        continue
    if case == "case1":
        ref = a[("case1_f32_state", label)]
        w = worst(ref, r32, bad, key)
        plain = max(abs(float(r64[m]) - float(r32[m])) / max(abs(float(r64[m])), abs(float(r32[m])))
                    for m in FLOOR)
        store = max(abs(float(r64[m]) - float(ref[m])) / max(abs(float(r64[m])), abs(float(ref[m])))
                    for m in FLOOR)
        line = (f"{case} {label}: against f64 with the plant's state in f32 {w:.2%} (largest above the floors); "
                f"against plain f64 {plain:.2%}, of which the plant's f32 state alone moves f64 {store:.2%}")
    else:
        line = f"{case} {label}: largest relative difference above the floors {worst(r64, r32, bad, key):.2%}"
    if label == "rise_ac_learning":
        ce, ae = float(r32["critic_error"]), float(r32["actor_error"])
        line += f"; f32 weights to W*: critic {ce:.1e}, actor {ae:.1e}"
        if not (ce <= 1e-3 and ae <= 1e-3):
            bad.append(f"{key}: learning-mode weights not within 1e-3 of W*")
    print(line)
if bad:
    print("FAILED: f32 against f64:\n  " + "\n  ".join(bad))
    sys.exit(1)
print("precision: steady RMSE and effort within 5 % of f64 for every controller on Case 1 "
      "(f64 with the plant's state in f32) and Case 2; learning-mode weights within 1e-3 of W*")
PY
