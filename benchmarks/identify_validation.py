"""Validation of fmwr.identify on synthetic logs (docs/identify.md): fit on straight,
sideways and spin; predict diagonal and combined 0.5 s and 1 s ahead from logged states
and open loop over each whole log, beside the kinematic and first-order-lag baselines.

    python benchmarks/identify_validation.py --out docs/figures

Prints the recovery table and the validation table (Markdown) and writes
``identify_validation.png`` (logged against predicted paths and speeds).
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from fmwr import conventions
from fmwr.identify import TRUTH, PhysicsPredictor, compare_models, identify, synthetic_logs, validation_table
from fmwr.identify.baselines import KinematicBaseline, LagBaseline
from fmwr.identify.model import windows_of
from fmwr.identify.validate import horizon_windows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="directory of the figure")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    train = synthetic_logs(("straight", "sideways", "spin"), seed=args.seed)
    test = synthetic_logs(("diagonal", "combined"), seed=args.seed + 1)
    t = time.perf_counter()
    fit = identify(train, fixed={"mb": TRUTH["mb"]})
    print(f"fit: {time.perf_counter() - t:.1f} s wall\n")
    print(fit.report())
    print("\n| parameter | truth | fitted | std | error |\n|---|---|---|---|---|")
    for n in fit.free:
        v, s = fit.values[n], fit.std[n]
        print(f"| {n} | {TRUTH[n]:.4g} | {v:.4g} | {s:.2g} | {100 * (v - TRUTH[n]) / max(abs(TRUTH[n]), 1e-9):+.1f} % |")
    # the plain model: a DC motor per wheel and the rigid body, no roller losses
    plain = identify(train, fixed={"mb": TRUTH["mb"], "roller_visc": 0.0, "roller_mu": 0.0})
    print(f"\nplain model (no roller losses): RMS normalised residual {plain.rms:.3g} (full model {fit.rms:.3g})")
    rows = compare_models(fit, train, test, others={"physics without roller losses": plain})
    print()
    print(validation_table(rows))
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        models = {"physics (fmwr)": PhysicsPredictor(fit),
                  "first-order lag": LagBaseline(train, fit.knowns, windows_of(train, 1.0, 0.5)),
                  "kinematic": KinematicBaseline(train, fit.knowns)}
        fig, axes = plt.subplots(2, len(test), figsize=(5.5 * len(test), 8.5))
        for j, log in enumerate(test):
            w = horizon_windows([log], None)
            tw = conventions.body_twist(np.concatenate([log.pose, log.velocity_or_differentiated()], axis=1))
            ax, av = axes[0, j], axes[1, j]
            ax.plot(log.pose[:, 0], log.pose[:, 1], "k.", ms=4, label="logged")
            av.plot(log.t, np.hypot(tw[:, 0], tw[:, 1]), "k.", ms=4, label="logged speed")
            for (name, m), style in zip(models.items(), ("C0-", "C1--", "C2:")):
                p = np.vstack([log.pose[:1], m.predict([log], w)[0]])
                ax.plot(p[:, 0], p[:, 1], style, label=f"{name}, open loop")
                v = np.gradient(p[:, :2], log.t, axis=0)
                av.plot(log.t, np.hypot(v[:, 0], v[:, 1]), style, label=name)
            ax.set_title(f"held-out '{log.name}': path (open loop from t = 0)")
            ax.set_xlabel("x (m)")
            ax.set_ylabel("y (m)")
            ax.axis("equal")
            ax.legend(fontsize=8)
            av.set_title(f"'{log.name}': speed ‖(ẋ, ẏ)‖")
            av.set_xlabel("t (s)")
            av.set_ylabel("m/s")
            av.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / "identify_validation.png", dpi=90)
        print(f"\nwrote {out / 'identify_validation.png'}")


if __name__ == "__main__":
    main()
