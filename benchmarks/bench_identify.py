"""What one Jacobian of fmwr.identify's fit costs: every window under every parameter set in
one core batch (what the fit does) against one batch plant per rollout, stepped in turn
(docs/decisions.md, decision 83).

    python benchmarks/bench_identify.py [--repeats 3]

The two are timed interleaved, repeat by repeat, and compared as a ratio of medians:
the machine is shared and noisy, so only the ratio means anything.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from fmwr import _fmwr
from fmwr.identify import TRUTH, synthetic_logs
from fmwr.identify.model import PARAMETERS, Knowns, Rollouts, held_average, vector, windows_of


def one_by_one(ro: Rollouts, values: np.ndarray, rows: np.ndarray) -> None:
    """The same rollouts, one batch plant of one robot each."""
    dicts = ro._dicts(values, rows)
    delay = values[:, PARAMETERS.index("delay")]
    for j, (d, w) in enumerate(zip(dicts, rows)):
        wd = ro.windows[int(w)]
        tau = held_average(ro.t0[w], ro.steps, ro.knowns.dt, delay[j], ro.logs[wd.log].t, ro.cmd[wd.log])
        plant = _fmwr.BatchPlant([d], [0], 1)
        for s in range(ro.steps):
            plant.step(np.ascontiguousarray(tau[s: s + 1]), None)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    logs = synthetic_logs(("straight", "sideways", "spin"))
    wins = windows_of(logs, 1.0, 0.5)
    ro = Rollouts(logs, wins, Knowns())
    n_sets = len(PARAMETERS) + 1
    values = np.repeat(vector(TRUTH)[None], n_sets * len(wins), axis=0)
    rows = np.tile(np.arange(len(wins)), n_sets)
    batch, single = [], []
    for _ in range(args.repeats):
        t = time.perf_counter()
        ro.run(values, rows)
        batch.append(time.perf_counter() - t)
        t = time.perf_counter()
        one_by_one(ro, values, rows)
        single.append(time.perf_counter() - t)
    b, s = float(np.median(batch)), float(np.median(single))
    print(f"{len(rows)} rollouts of {ro.steps} steps ({len(wins)} windows x {n_sets} parameter sets)")
    print(f"one batch:            {b:.3f} s (median of {args.repeats})")
    print(f"one plant per window: {s:.3f} s")
    print(f"ratio:                {s / b:.1f}x")


if __name__ == "__main__":
    main()
