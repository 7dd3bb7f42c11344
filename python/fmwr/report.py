"""Reproduce Section 4 of the paper: run both cases for every controller, write the
figures, the metrics (JSON and CSV) and ``report.md``, which states from the
numbers which of the paper's claims hold.

>>> from fmwr import report
>>> path = report.reproduce("out", seed=0)                      # doctest: +SKIP

The claims checked (paper, Section 4):

1. RISE-AC RL tracks more closely than Robust-based RL (steady-state and
   whole-run RMSE per channel; Figs. 3, 4a, 7, 8).
2. … with less control effort (Fig. 10: H = 1289 vs 1392 N·m·s in Case 2).
3. Its actor and critic weights converge within about 6 s (Figs. 5, 9).

The ablations (``rise_only``, ``ac_only``, ``rise_lqr``, ``lqr``,
``computed_torque``) and the learning mode (``rise_ac (extrapolated)``) are
compared the same way. Every sentence of the verdicts is computed from the
metrics of the runs, so the wording follows the data.
"""
from __future__ import annotations

import csv
import json
import math
import os
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

import numpy as np

from . import _fmwr
from .controllers import NAMES, Controller, as_controller
from .result import ResultSet, SimulationResult
from .scenario import Scenario, as_scenario
from .simulate import simulate

#: The two cases of Section 4.2.
CASES: Tuple[str, ...] = ("case1", "case2")
#: Label of the learning mode of RISE-AC.
EXTRAPOLATED = "rise_ac (extrapolated)"
#: Default controllers of ``reproduce``: every shipped controller and the learning mode.
DEFAULT_CONTROLLERS: Tuple[str, ...] = tuple(NAMES) + (EXTRAPOLATED,)
#: The paper's control effort H in Case 2 (Fig. 10), N·m·s.
PAPER_EFFORT_CASE2: Dict[str, float] = {"rise_ac": 1289.0, "robust_rl": 1392.0}
#: The paper's weight convergence time (Fig. 9), s.
PAPER_SETTLE = 6.0
#: "about 6 s": the tolerance of claim 3, s.
SETTLE_TOLERANCE = 1.5
#: Ratios within this band count as "about the same".
SAME_BAND = 0.10
#: Start of the steady part in the metrics (rust/core/metrics.rs), s.
T_STEADY = 20.0
#: Paper names of the compared controllers.
PAPER_NAMES = {"rise_ac": "RISE-AC RL", "robust_rl": "Robust-based RL"}
#: What each controller is, for the report.
DESCRIPTIONS = {
    "rise_ac": "the paper's RISE-based actor–critic (Table 1)",
    "robust_rl": "the paper's baseline, actor–critic with the robust cost, no RISE (Table 1)",
    "ac_only": "RISE-AC without RISE (ablation)",
    "rise_only": "feed-forward + RISE, no learning (ablation)",
    "rise_lqr": "RISE + the fixed ideal policy W* (ablation)",
    "lqr": "the fixed ideal policy W*, no RISE (ablation)",
    "computed_torque": "nominal feedback linearisation with PD gains (baseline)",
    EXTRAPOLATED: "RISE-AC in the learning mode (Bellman-error extrapolation)",
}

_DIVERGED_T = re.compile(r"t\s*=\s*([-+0-9.eE]+)\s*s")


# ---------------------------------------------------------------------------
# controllers and runs


def parse_controller(spec: Union[str, Controller]) -> Controller:
    """A Controller from ``NAME``, ``NAME (extrapolated)`` or ``NAME:extrapolated``.

    Raises:
        ValueError: an unknown name or mode.
    """
    if isinstance(spec, Controller):
        return spec
    s = str(spec).strip()
    m = re.fullmatch(r"([A-Za-z_]+)\s*(?:\(\s*([A-Za-z_]+)\s*\)|:\s*([A-Za-z_]+))?", s)
    if not m:
        raise ValueError(f"bad controller {spec!r}: use a name ({', '.join(NAMES)}), optionally 'NAME (extrapolated)'")
    name, mode = m.group(1), m.group(2) or m.group(3)
    if name not in NAMES:
        raise ValueError(f"unknown controller {name!r}; valid: {', '.join(NAMES)} (and 'NAME (extrapolated)')")
    if mode is None:
        return Controller(name)
    if mode not in ("extrapolated", "paper"):
        raise ValueError(f"unknown learning mode {mode!r} in {spec!r}; valid: extrapolated, paper")
    from .controllers import LEARNING_CONTROLLERS

    if name not in LEARNING_CONTROLLERS:
        raise ValueError(f"the learning mode '{mode}' needs an actor-critic controller "
                         f"({', '.join(LEARNING_CONTROLLERS)}), not {name!r}")
    return Controller(name, learning=mode)


def parse_controllers(specs: Union[str, Iterable[Union[str, Controller]]]) -> List[Controller]:
    """Controllers from a comma-separated string or a list (see :func:`parse_controller`)."""
    if isinstance(specs, str):
        items = [s for s in (p.strip() for p in specs.split(",")) if s]
        if not items:
            raise ValueError("no controllers given")
    else:
        items = list(specs)  # type: ignore[arg-type]
    out = [parse_controller(s) for s in items]
    labels = [c.label for c in out]
    dup = sorted({x for x in labels if labels.count(x) > 1})
    if dup:
        raise ValueError(f"controller given twice: {', '.join(dup)}")
    return out


def diverged_time(message: str) -> float:
    """The time (s) in a SimulationDiverged message (NaN if it gives none)."""
    m = _DIVERGED_T.search(message)
    return float(m.group(1)) if m else float("nan")


@dataclass
class Outcome:
    """One run: a result, or the message of a divergence.

    Attributes:
        scenario: the scenario. controller: the controller. seed: its seed.
        result: the SimulationResult (None if diverged; arrays may be dropped with
            :meth:`drop_arrays` once figures are written).
        error: the SimulationDiverged message, or None.
        extras: numbers the report needs from the time series (effort split,
            share of the RL and RISE terms, weight norms), computed while the
            arrays are alive.
    """

    scenario: Scenario
    controller: Controller
    seed: int
    result: Optional[SimulationResult] = None
    error: Optional[str] = None
    extras: Dict[str, float] = field(default_factory=dict)

    @property
    def label(self) -> str:
        return self.controller.label

    @property
    def ok(self) -> bool:
        return self.result is not None

    @property
    def diverged_at(self) -> Optional[float]:
        return None if self.error is None else diverged_time(self.error)

    @property
    def metrics(self) -> Dict[str, Any]:
        return {} if self.result is None else self.result.metrics

    def row(self) -> Dict[str, Any]:
        """A flat dict: scenario, controller, seed, status, diverged_at, metrics, extras."""
        out: Dict[str, Any] = {
            "scenario": self.scenario.name,
            "controller": self.label,
            "seed": self.seed,
            "status": "ok" if self.ok else "diverged",
            "diverged_at": self.diverged_at,
            "error": self.error,
        }
        if self.result is not None:
            flat = self.result.flat_metrics()
            for k in ("scenario", "controller", "seed"):
                flat.pop(k, None)
            out.update(flat)
            out.update(self.extras)
        return out

    def drop_arrays(self) -> None:
        """Keep the metrics, free the time series."""
        if self.result is not None and self.result.recorded:
            self.result = SimulationResult({"metrics": self.result.metrics, "W_star": self.result.W_star},
                                           self.scenario, self.controller, self.seed)


def _extras(r: SimulationResult) -> Dict[str, float]:
    """Numbers from the time series: effort before/after the steady start, RMS of the
    RL and RISE parts over the steady part, weight norms and initial weight errors."""
    if not r.recorded:
        return {}
    dt = float(r.scenario.dt)
    tau = np.abs(r.tau[:-1]).sum(axis=1) * dt
    ts = T_STEADY if float(r.t[-1]) > T_STEADY else 0.0
    steady = r.t[:-1] >= ts - 1e-12
    m = r.t >= ts - 1e-12
    out = {
        "effort_transient": float(tau[~steady].sum()),
        "effort_steady": float(tau[steady].sum()),
        "F_rl_rms_steady": float(np.sqrt(np.mean(np.sum(r.F_rl[m] ** 2, axis=1)))),
        "chi_rms_steady": float(np.sqrt(np.mean(np.sum(r.chi[m] ** 2, axis=1)))),
        "F_ff_rms_steady": float(np.sqrt(np.mean(np.sum(r.F_ff[m] ** 2, axis=1)))),
    }
    if r.has_weights:
        out["Wc_norm_final"] = float(np.linalg.norm(r.Wc[-1]))
        out["Wa_norm_final"] = float(np.linalg.norm(r.Wa[-1]))
        if r.W_star is not None:
            out["W_star_norm"] = float(np.linalg.norm(r.W_star))
            out["critic_error_initial"] = float(r.critic_error[0])
            out["actor_error_initial"] = float(r.actor_error[0])
    return out


def run_case(
    scenario: Union[Scenario, str],
    controllers: Sequence[Union[str, Controller]],
    seed: int = 0,
    *,
    on_done: Optional[Callable[[Outcome], None]] = None,
) -> List[Outcome]:
    """Run every controller on ``scenario``; a divergence becomes an Outcome with
    ``error`` set (never an exception). ``on_done`` is called after each run."""
    scn = as_scenario(scenario)
    out: List[Outcome] = []
    for spec in controllers:
        ctrl = parse_controller(spec) if isinstance(spec, str) else as_controller(spec)
        try:
            res = simulate(scn, ctrl, seed)
            oc = Outcome(scn, ctrl, seed, result=res, extras=_extras(res))
        except _fmwr.SimulationDiverged as e:
            oc = Outcome(scn, ctrl, seed, error=str(e))
        out.append(oc)
        if on_done is not None:
            on_done(oc)
    return out


# ---------------------------------------------------------------------------
# number formatting


def fmt(v: Any, digits: int = 3) -> str:
    """A number with ``digits`` significant digits; NaN → "—", inf → "∞"."""
    if v is None:
        return "—"
    if isinstance(v, (list, tuple)):
        return "/".join(fmt(x, digits) for x in v)
    try:
        x = float(v)
    except (TypeError, ValueError):
        return str(v)
    if math.isnan(x):
        return "—"
    if math.isinf(x):
        return "∞" if x > 0 else "−∞"
    if x == 0:
        return "0"
    if 1e-3 <= abs(x) < 1e5:
        s = f"{x:.{digits}g}"
        if "e" in s:  # .3g of 1234 gives 1.23e+03
            s = f"{x:.0f}"
        return s
    return f"{x:.{max(digits - 1, 1)}e}"


def times(k: float) -> str:
    """A ratio as ``8.3×`` / ``130×``."""
    if not np.isfinite(k):
        return "∞×" if k > 0 else "—"
    if k >= 100:
        return f"{k:.0f}×"
    if k >= 10:
        return f"{k:.1f}×"
    return f"{k:.2g}×"


def _ratio_words(a: float, b: float, smaller: str = "smaller", larger: str = "larger") -> str:
    """How ``a`` compares with ``b``: "8.3× smaller", "2.1× larger", "about the same"."""
    if not (np.isfinite(a) and np.isfinite(b)):
        return "not comparable"
    if a == b:
        return "equal"
    if a <= 0 and b <= 0:
        return "equal"
    if a <= 0:
        return f"∞× {smaller}"
    if b <= 0:
        return f"∞× {larger}"
    k = b / a
    if abs(k - 1.0) <= SAME_BAND:
        return f"about the same ({100 * (a - b) / b:+.1f} %)"
    return f"{times(k)} {smaller}" if k > 1 else f"{times(1 / k)} {larger}"


def _pct(a: float, b: float) -> str:
    if not (np.isfinite(a) and np.isfinite(b)) or b == 0:
        return "—"
    return f"{100 * (a - b) / b:+.1f} %"


def _geo(xs: Sequence[float]) -> float:
    xs = [x for x in xs if np.isfinite(x) and x > 0]
    return float(np.exp(np.mean(np.log(xs)))) if xs else float("nan")


# ---------------------------------------------------------------------------
# tables

#: Columns of the metrics table: header, metric key (flat), digits.
TABLE_COLUMNS: Tuple[Tuple[str, str], ...] = (
    ("RMSE x (m)", "rmse_x"),
    ("RMSE y (m)", "rmse_y"),
    ("RMSE φ (rad)", "rmse_phi"),
    ("steady RMSE x (m)", "rmse_steady_x"),
    ("steady RMSE y (m)", "rmse_steady_y"),
    ("steady RMSE φ (rad)", "rmse_steady_phi"),
    ("effort H (N·m·s)", "effort"),
    ("effort ∫‖τ‖₂ (N·m·s)", "effort_l2"),
    ("peak torque (N·m)", "peak_torque"),
    ("weight settle (s)", "weight_settle_time"),
    ("critic error", "critic_error"),
    ("actor error", "actor_error"),
)
_SHORT_HEADERS = ("rmse_x", "rmse_y", "rmse_phi", "steady_x", "steady_y", "steady_phi", "H", "H_l2", "peak",
                  "settle", "crit_err", "act_err")


def table_rows(outcomes: Sequence[Outcome]) -> List[List[str]]:
    """Formatted rows (controller first); a diverged run reads "diverged at t = … s"."""
    rows = []
    for oc in outcomes:
        if oc.ok:
            flat = oc.row()
            rows.append([oc.label] + [fmt(flat.get(k)) for _, k in TABLE_COLUMNS])
        else:
            t = oc.diverged_at
            msg = f"diverged at t = {t:.3g} s" if t is not None and np.isfinite(t) else "diverged"
            rows.append([oc.label, msg] + ["—"] * (len(TABLE_COLUMNS) - 1))
    return rows


def markdown_table(outcomes: Sequence[Outcome]) -> str:
    """The metrics table as GitHub markdown."""
    head = ["controller"] + [h for h, _ in TABLE_COLUMNS]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join(["---"] + ["---:"] * len(TABLE_COLUMNS)) + "|"]
    for row in table_rows(outcomes):
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def text_table(outcomes: Sequence[Outcome]) -> str:
    """The metrics table as aligned plain text (for the terminal)."""
    head = ["controller"] + list(_SHORT_HEADERS)
    rows = table_rows(outcomes)
    # a divergence message spans the metric columns
    widths = [max(len(head[0]), *(len(r[0]) for r in rows))] if rows else [len(head[0])]
    for j in range(1, len(head)):
        widths.append(max([len(head[j])] + [len(r[j]) for r in rows if not r[1].startswith("diverged")]))
    lines = ["  ".join(h.rjust(w) if j else h.ljust(w) for j, (h, w) in enumerate(zip(head, widths)))]
    for r in rows:
        if r[1].startswith("diverged"):
            lines.append(r[0].ljust(widths[0]) + "  " + r[1])
        else:
            lines.append("  ".join(c.rjust(w) if j else c.ljust(w) for j, (c, w) in enumerate(zip(r, widths))))
    long = any(float(oc.scenario.duration) > T_STEADY for oc in outcomes)
    steady = f"t ≥ {T_STEADY:g} s" if long else "the whole run, shorter than 20 s"
    units = f"units: rmse m/m/rad (steady: {steady}); H, H_l2 N·m·s; peak N·m; settle s; errors ‖Ŵ−W*‖/‖W*‖"
    return "\n".join(lines + [units])


# ---------------------------------------------------------------------------
# metrics files


def _jsonable(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, (np.floating, np.integer)):
        v = v.item()
    if isinstance(v, float):
        if math.isnan(v):
            return None
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
    return v


def metrics_rows(outcomes: Iterable[Outcome]) -> List[Dict[str, Any]]:
    """One flat dict per run (see :meth:`Outcome.row`)."""
    return [oc.row() for oc in outcomes]


def write_metrics(out_dir: Union[str, Path], outcomes: Sequence[Outcome], meta: Optional[Mapping[str, Any]] = None,
                  stem: str = "metrics") -> Tuple[Path, Path]:
    """Write ``{stem}.json`` (strict JSON: NaN → null, ∞ → "inf") and ``{stem}.csv``.

    Returns:
        The two paths.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows = metrics_rows(outcomes)
    doc = {**dict(meta or {}), "runs": rows}
    pj = out / f"{stem}.json"
    pj.write_text(json.dumps(_jsonable(doc), indent=2, allow_nan=False) + "\n", encoding="utf-8")
    keys: List[str] = []
    for r in rows:
        for k in r:
            if k not in keys:
                keys.append(k)
    pc = out / f"{stem}.csv"
    with pc.open("w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in keys})
    return pj, pc


# ---------------------------------------------------------------------------
# figures


@dataclass
class Figure:
    """A written figure: file name, caption, paper figure it reproduces."""

    file: str
    caption: str
    paper: str = ""


def _save(fig: Any, path: Path, dpi: int = 150) -> None:
    fig.savefig(path, dpi=dpi)
    if "matplotlib.pyplot" in sys.modules:
        import matplotlib.pyplot as plt

        plt.close(fig)


#: Jobs of the forked figure workers: set just before the fork, read by the children.
_FORK_JOBS: Optional[Tuple[Sequence[Tuple[str, Callable[[], Any]]], Path, int]] = None


def _render_one(i: int) -> str:
    assert _FORK_JOBS is not None
    jobs, out, dpi = _FORK_JOBS
    name, make = jobs[i]
    _save(make(), out / name, dpi)
    return name


def default_workers() -> int:
    """Figure worker processes: one per CPU, at most 4; 1 where fork is unavailable."""
    import multiprocessing as mp

    if not sys.platform.startswith("linux") or "fork" not in mp.get_all_start_methods():
        return 1
    try:
        n = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover
        n = os.cpu_count() or 1
    return max(1, min(n, 4))


def _render(jobs: Sequence[Tuple[str, Callable[[], Any]]], out: Path, dpi: int, workers: Optional[int],
            on_figure: Optional[Callable[[str], None]]) -> None:
    """Draw and save ``(file name, make figure)`` jobs, in forked workers if asked."""
    global _FORK_JOBS
    n = default_workers() if workers is None else max(1, int(workers))
    n = min(n, len(jobs))
    if n <= 1 or default_workers() <= 1:
        for name, make in jobs:
            _save(make(), out / name, dpi)
            if on_figure is not None:
                on_figure(name)
        return
    import multiprocessing as mp

    _FORK_JOBS = (jobs, out, dpi)
    try:
        with mp.get_context("fork").Pool(n) as pool:
            for name in pool.imap_unordered(_render_one, range(len(jobs))):
                if on_figure is not None:
                    on_figure(name)
    finally:
        _FORK_JOBS = None


def _pair(outcomes: Sequence[Outcome]) -> List[SimulationResult]:
    """RISE-AC and Robust-based RL (the paper's comparison), or what there is."""
    by = {oc.label: oc for oc in outcomes if oc.ok}
    rs = [by[k].result for k in ("rise_ac", "robust_rl") if k in by]
    if not rs:
        rs = [oc.result for oc in outcomes if oc.ok][:2]
    return [r for r in rs if r is not None]


def case_figures(
    outcomes: Sequence[Outcome],
    out_dir: Union[str, Path],
    *,
    dpi: int = 150,
    on_figure: Optional[Callable[[str], None]] = None,
    workers: Optional[int] = None,
) -> List[Figure]:
    """Write the figures of one case as PNG; returns what was written.

    ``workers`` > 1 draws figures in that many forked processes (Linux only;
    default: up to 4, one per CPU); ``on_figure(name)`` is called as each is written.
    """
    from . import plot

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ok = [oc for oc in outcomes if oc.ok]
    if not ok:
        return []
    case = outcomes[0].scenario.name
    n1 = "3" if case == "case1" else "7"
    all_rs = ResultSet([oc.result for oc in ok if oc.result is not None])
    pair = ResultSet(_pair(outcomes))
    div = {oc.label: (oc.diverged_at if oc.diverged_at is not None else float("nan")) for oc in outcomes if not oc.ok}
    div_note = "; ".join(f"{k} diverged at t = {fmt(v)} s and is not drawn" for k, v in div.items())
    pair_names = " vs ".join(r.label for r in pair)
    lead = next((r for r in pair if r.controller.name == "rise_ac"), pair[0] if len(pair) else all_rs[0])
    learners = ResultSet([r for r in all_rs if r.has_weights and r.controller.name in ("rise_ac", "robust_rl", "ac_only")])
    paper_fig = {
        "trajectory": f"Fig. {n1}",
        "errors": "Fig. 4a" if case == "case1" else "Fig. 8a",
        "torques": "Fig. 4b" if case == "case1" else "",
        "weights": "Fig. 5" if case == "case1" else "Fig. 9",
        "com": "Fig. 6" if case == "case2" else "",
        "rmse": "Fig. 8b" if case == "case2" else "",
        "effort": "Fig. 10" if case == "case2" else "",
    }
    jobs: List[Tuple[str, str, Callable[[], Any]]] = [
        ("trajectory", f"XY path of {pair_names} against the reference circle; the inset zooms on the steady-state "
                       f"laps (t ≥ {T_STEADY:g} s) through the last reference point.",
         lambda: plot.trajectory(pair)),
        ("trajectory_all", "XY paths of every controller that did not diverge" + (f" ({div_note})" if div else "") + ".",
         lambda: plot.trajectory(all_rs)),
        ("errors", f"x, y, φ tracking errors of {pair_names}; right: 0.5 s moving RMS over the steady part, log scale.",
         lambda: plot.errors(pair)),
        ("errors_all", "Tracking errors of every controller that did not diverge" + (f" ({div_note})" if div else "") + ".",
         lambda: plot.errors(all_rs)),
        ("torques", f"Wheel torques of {pair_names}; right: the last reference period, raw and 0.1 s moving mean.",
         lambda: plot.torques(pair)),
        ("rmse", "RMSE per channel of every controller, whole run and steady part (log)"
                 + (f"; {', '.join(div)} diverged" if div else "") + ".",
         lambda: plot.rmse_bars(all_rs, diverged=div)),
        ("effort", "Control effort H = ∫Σ|τi|dt and ∫‖τ‖₂dt of every controller"
                   + (f" (the paper's Case 2 values: RISE-AC 1289, Robust-based RL 1392 N·m·s)" if case == "case2" else "") + ".",
         lambda: plot.effort_bars(all_rs, diverged=div, paper=PAPER_EFFORT_CASE2 if case == "case2" else None)),
        ("wheels", f"Wheel normal loads and slip ratios of {pair_names}.", lambda: plot.wheels(pair)),
    ]
    if np.ptp(lead.com, axis=0).max() > 0 or np.ptp(lead.mass) > 0:
        jobs.insert(6, ("com", "COM path in the body frame inside the footprint, and cx, cy and the body mass over time.",
                        lambda: plot.com(lead)))
    if lead.has_weights:
        jobs.append(("weights", f"Critic and actor weights of {lead.label} and their distance to the ideal weights W*.",
                     lambda: plot.weights(lead)))
    if len(learners) > 1:
        jobs.append(("weights_all", "Weights of every actor–critic controller that did not diverge and their distance to W*.",
                     lambda: plot.weights(learners)))
    if len(learners):
        jobs.append(("bellman", "Bellman error of the actor–critic controllers (0.1 s moving RMS, log).",
                     lambda: plot.bellman(learners)))
    if np.any(lead.chi != 0.0):
        jobs.append(("disturbance", f"RISE estimate −χ of {lead.label} against the true lumped disturbance.",
                     lambda: plot.disturbance(lead)))
    names = [f"{case}_{key}.png" for key, _, _ in jobs]
    _render(list(zip(names, [make for _, _, make in jobs])), out, dpi, workers, on_figure)
    return [Figure(name, caption, paper_fig.get(key, "")) for name, (key, caption, _) in zip(names, jobs)]


# ---------------------------------------------------------------------------
# verdicts


def _get(outcomes: Sequence[Outcome], label: str) -> Optional[Outcome]:
    for oc in outcomes:
        if oc.label == label:
            return oc
    return None


def _missing(oc: Optional[Outcome], label: str) -> Optional[str]:
    if oc is None:
        return f"{label} was not run"
    if not oc.ok:
        return f"{label} diverged at t = {fmt(oc.diverged_at)} s"
    return None


def _steady_def(oc: Outcome) -> str:
    """What "steady" means for this run (as in the metrics)."""
    return f"t ≥ {T_STEADY:g} s" if float(oc.scenario.duration) > T_STEADY else "whole run, as it is shorter than 20 s"


def _chan(v: Sequence[float]) -> str:
    return "/".join(fmt(x) for x in v)


def claim_tracking(case: str, outcomes: Sequence[Outcome]) -> Tuple[str, str]:
    """Claim 1 for one case: ``(verdict, sentence)``; verdict is holds / partly holds /
    does not hold / cannot be tested."""
    a, b = _get(outcomes, "rise_ac"), _get(outcomes, "robust_rl")
    miss = _missing(a, "rise_ac") or _missing(b, "robust_rl")
    if miss:
        return "cannot be tested", f"{case}: cannot be tested ({miss})."
    assert a is not None and b is not None
    sa, sb = a.metrics["rmse_steady"], b.metrics["rmse_steady"]
    wa, wb = a.metrics["rmse"], b.metrics["rmse"]
    steady_better = [x < y for x, y in zip(sa, sb)]
    whole_better = [x < y for x, y in zip(wa, wb)]
    if all(steady_better) and all(whole_better):
        verdict = "holds"
    elif not any(steady_better) and not any(whole_better):
        verdict = "does not hold"
    else:
        verdict = "partly holds"
    sr = ", ".join(f"{c} {_ratio_words(x, y)}" for c, x, y in zip(("x", "y", "φ"), sa, sb))
    wr = ", ".join(f"{c} {_ratio_words(x, y)}" for c, x, y in zip(("x", "y", "φ"), wa, wb))
    text = (f"{case}: **{verdict}**: steady RMSE ({_steady_def(a)}) x/y/φ {_chan(sa)} vs {_chan(sb)} (m, m, rad): "
            f"{sr}; whole-run RMSE {_chan(wa)} vs {_chan(wb)}: {wr}.")
    return verdict, text


def claim_effort(case: str, outcomes: Sequence[Outcome]) -> Tuple[str, str]:
    """Claim 2 for one case."""
    a, b = _get(outcomes, "rise_ac"), _get(outcomes, "robust_rl")
    miss = _missing(a, "rise_ac") or _missing(b, "robust_rl")
    if miss:
        return "cannot be tested", f"{case}: cannot be tested ({miss})."
    assert a is not None and b is not None
    ha, hb = float(a.metrics["effort"]), float(b.metrics["effort"])
    verdict = "holds" if ha < hb else "does not hold"
    text = (f"{case}: **{verdict}**: H = {fmt(ha)} vs {fmt(hb)} N·m·s, RISE-AC uses {_pct(ha, hb)} "
            f"({_ratio_words(ha, hb, 'less', 'more')}) effort than Robust-based RL")
    ta, tb = a.extras.get("effort_transient"), b.extras.get("effort_transient")
    if ta is not None and tb is not None and float(a.scenario.duration) > T_STEADY:
        text += (f"; of this, the first {T_STEADY:g} s take {fmt(ta)} vs {fmt(tb)} and the steady part "
                 f"{fmt(a.extras['effort_steady'])} vs {fmt(b.extras['effort_steady'])} N·m·s")
    text += f"; ∫‖τ‖₂dt {fmt(a.metrics['effort_l2'])} vs {fmt(b.metrics['effort_l2'])} N·m·s"
    if case == "case2":
        pa, pb = PAPER_EFFORT_CASE2["rise_ac"], PAPER_EFFORT_CASE2["robust_rl"]
        text += (f". The paper reports {pa:g} vs {pb:g} N·m·s ({_pct(pa, pb)}); our H is "
                 f"{times(pa / ha) if ha > 0 else '—'} (RISE-AC) and {times(pb / hb) if hb > 0 else '—'} "
                 f"(Robust-based RL) smaller than the paper's")
        if float(a.scenario.duration) != 50.0:
            text += f" (our run lasts {a.scenario.duration:g} s, the paper's 50 s)"
    return verdict, text + "."


def claim_weights(case: str, outcomes: Sequence[Outcome]) -> Tuple[str, str]:
    """Claim 3 for one case."""
    a = _get(outcomes, "rise_ac")
    miss = _missing(a, "rise_ac")
    if miss:
        return "cannot be tested", f"{case}: cannot be tested ({miss})."
    assert a is not None
    ts = float(a.metrics.get("weight_settle_time", float("nan")))
    ce, ae = float(a.metrics.get("critic_error", float("nan"))), float(a.metrics.get("actor_error", float("nan")))
    T = float(a.scenario.duration)
    if not np.isfinite(ts):
        return "cannot be tested", f"{case}: cannot be tested (no weight settle time)."
    if T < PAPER_SETTLE + SETTLE_TOLERANCE:
        verdict = "cannot be tested"
        head = f"{case}: **{verdict}** over a {T:g} s run (the claim is about 6 s); the weights settle by {fmt(ts)} s"
    elif ts <= PAPER_SETTLE + SETTLE_TOLERANCE:
        verdict = "holds"
        head = f"{case}: **{verdict}**: the weights stay within 5 % of their final values after {fmt(ts)} s (≤ about {PAPER_SETTLE:g} s)"
    else:
        verdict = "does not hold"
        head = f"{case}: **{verdict}**: the weights settle only after {fmt(ts)} s (paper: about {PAPER_SETTLE:g} s)"
    parts = [head]
    if np.isfinite(ce) and np.isfinite(ae):
        if max(ce, ae) < 0.05:
            parts.append(f"and they settle on the ideal weights W* (final ‖Ŵc−W*‖/‖W*‖ = {fmt(ce)}, ‖Ŵa−W*‖/‖W*‖ = {fmt(ae)})")
        else:
            s = (f"but not on the ideal weights W*: final ‖Ŵc−W*‖/‖W*‖ = {fmt(ce)}, ‖Ŵa−W*‖/‖W*‖ = {fmt(ae)}")
            ci = a.extras.get("critic_error_initial")
            if ci is not None and ci < 0.01:
                s += " although they start at W* (initial error " + fmt(ci) + "): learning moves them away from it"
            wa, wc = a.extras.get("Wa_norm_final"), a.extras.get("Wc_norm_final")
            if wa is not None and wc:
                s += f"; ‖Ŵa‖/‖Ŵc‖ = {fmt(wa / wc)} at the end"
            parts.append(s)
    text = ", ".join(parts) + "."
    b = _get(outcomes, "robust_rl")
    if b is not None and b.ok and np.isfinite(float(b.metrics.get("critic_error", float("nan")))):
        bi = b.extras.get("critic_error_initial")
        text += (f" For comparison, Robust-based RL's weights settle after {fmt(b.metrics.get('weight_settle_time'))} s"
                 + (f" from W* (initial error {fmt(bi)})" if bi is not None and bi < 0.01 else "")
                 + f" and end at {fmt(b.metrics.get('critic_error'))} (critic) and {fmt(b.metrics.get('actor_error'))} (actor) from W*.")
    return verdict, text


def claim_cell(claim: int, case: str, outcomes: Sequence[Outcome]) -> str:
    """A short verdict with its key number, for the summary table."""
    fn = (claim_tracking, claim_effort, claim_weights)[claim - 1]
    verdict = fn(case, outcomes)[0]
    a, b = _get(outcomes, "rise_ac"), _get(outcomes, "robust_rl")
    if verdict == "cannot be tested" or a is None or not a.ok:
        return verdict
    if claim == 1 and b is not None and b.ok:
        ks = [y / x for x, y in zip(a.metrics["rmse_steady"], b.metrics["rmse_steady"]) if x > 0]
        kw = [y / x for x, y in zip(a.metrics["rmse"], b.metrics["rmse"]) if x > 0]
        if ks and kw:
            return (f"{verdict} (RMSE of robust_rl / rise_ac: steady {times(min(ks))}–{times(max(ks))}, "
                    f"whole run {times(min(kw))}–{times(max(kw))})")
    if claim == 2 and b is not None and b.ok:
        return f"{verdict} (H {fmt(a.metrics['effort'])} vs {fmt(b.metrics['effort'])} N·m·s)"
    if claim == 3:
        ce, ae = float(a.metrics.get("critic_error", float("nan"))), float(a.metrics.get("actor_error", float("nan")))
        far = np.isfinite(ce) and np.isfinite(ae) and max(ce, ae) >= 0.05
        return (f"{verdict} (settle {fmt(a.metrics.get('weight_settle_time'))} s"
                + (f"; but not on W*: final ‖Ŵ−W*‖/‖W*‖ up to {fmt(max(ce, ae))})" if far else ")"))
    return verdict


def _steady_cmp(a: Outcome, b: Outcome) -> str:
    """"A has k× smaller steady RMSE than B (x/y/φ …)" from the metrics."""
    sa, sb = a.metrics["rmse_steady"], b.metrics["rmse_steady"]
    g = _geo([y / x for x, y in zip(sa, sb) if x > 0])
    if not np.isfinite(g):
        return "steady RMSE not comparable"
    per = "/".join(_ratio_words(x, y).split(" (")[0] for x, y in zip(sa, sb))
    if abs(g - 1) <= SAME_BAND:
        word = "about the same steady RMSE as"
    elif g > 1:
        word = f"{times(g)} smaller steady RMSE than"
    else:
        word = f"{times(1 / g)} larger steady RMSE than"
    return f"{word} {b.label} (geometric mean over x, y, φ; per channel {per})"


def _effort_cmp(a: Outcome, b: Outcome) -> str:
    ha, hb = float(a.metrics["effort"]), float(b.metrics["effort"])
    return f"effort {fmt(ha)} vs {fmt(hb)} N·m·s ({_pct(ha, hb)})"


def ablations(case: str, outcomes: Sequence[Outcome]) -> List[str]:
    """Sentences on what each part contributes, from pairs of runs."""
    g = {oc.label: oc for oc in outcomes}
    out: List[str] = []

    def both(x: str, y: str) -> Optional[Tuple[Outcome, Outcome]]:
        a, b = g.get(x), g.get(y)
        if a is None or b is None:
            return None
        return a, b

    p = both("rise_ac", "rise_only")
    if p and all(o.ok for o in p):
        a, b = p
        s = (f"**Learning on top of RISE** (rise_ac vs rise_only): rise_ac has {_steady_cmp(a, b)}, "
             f"{_effort_cmp(a, b)}")
        fr, ch = a.extras.get("F_rl_rms_steady"), a.extras.get("chi_rms_steady")
        if fr is not None and ch:
            s += f"; in the steady part the RL term's RMS is {fmt(100 * fr / ch)} % of the RISE term's ({fmt(fr)} vs {fmt(ch)} N)"
        wa, wc = a.extras.get("Wa_norm_final"), a.extras.get("Wc_norm_final")
        if wa is not None and wc:
            s += f"; ‖Ŵa‖/‖Ŵc‖ = {fmt(wa / wc)} at the end"
        gains = a.controller.gains
        from .controllers import TABLE1

        t1 = TABLE1.get("rise_ac", {})
        e1, e2 = gains.get("eta_a1", t1.get("eta_a1")), gains.get("eta_a2", t1.get("eta_a2"))
        if e1 is not None and e2 is not None and wa is not None and wc:
            s += (f" (Table 1's η_a1/(η_a1+η_a2) = {fmt(e1 / (e1 + e2))}: the actor is pulled towards a "
                  f"{fmt(e1 / (e1 + e2))}-scaled copy of the critic)")
        out.append(s + ".")
    p = both("rise_ac", "ac_only")
    if p:
        a, b = p
        if a.ok and not b.ok:
            out.append(f"**RISE under the learning** (rise_ac vs ac_only): without RISE the same actor–critic "
                       f"diverges at t = {fmt(b.diverged_at)} s; with it the loop is stable.")
        elif a.ok and b.ok:
            out.append(f"**RISE under the learning** (rise_ac vs ac_only): rise_ac has {_steady_cmp(a, b)}, {_effort_cmp(a, b)}.")
    p = both("rise_lqr", "lqr")
    if p and all(o.ok for o in p):
        a, b = p
        out.append(f"**RISE on a fixed policy** (rise_lqr vs lqr): RISE gives {_steady_cmp(a, b)}, {_effort_cmp(a, b)}.")
    p = both("rise_ac", "rise_lqr")
    if p and all(o.ok for o in p):
        a, b = p
        out.append(f"**Online learning vs the ideal fixed policy W\\*, with RISE** (rise_ac vs rise_lqr): rise_ac has "
                   f"{_steady_cmp(a, b)}, {_effort_cmp(a, b)}.")
    p = both("robust_rl", "lqr")
    if p and all(o.ok for o in p):
        a, b = p
        out.append(f"**Online learning vs W\\*, without RISE** (robust_rl vs lqr): robust_rl has {_steady_cmp(a, b)}, "
                   f"{_effort_cmp(a, b)}.")
    p = both("computed_torque", "rise_ac")
    if p and all(o.ok for o in p):
        a, b = p
        s = f"**Nominal-model baseline** (computed_torque): {_steady_cmp(a, b)}, {_effort_cmp(a, b)}"
        c = g.get("robust_rl")
        if c is not None and c.ok:
            s += f"; against robust_rl: {_steady_cmp(a, c)}"
        out.append(s + ".")
    for lab, oc in g.items():
        if not oc.ok and lab != "ac_only":
            out.append(f"**{lab}** diverged at t = {fmt(oc.diverged_at)} s.")
    return [f"{case}: {s}" for s in out]


def learning_mode(case: str, outcomes: Sequence[Outcome]) -> List[str]:
    """Sentences on the learning mode against the paper mode and the ideal policy."""
    g = {oc.label: oc for oc in outcomes}
    x, a, r = g.get(EXTRAPOLATED), g.get("rise_ac"), g.get("rise_lqr")
    if x is None:
        return []
    if not x.ok:
        return [f"{case}: {EXTRAPOLATED} diverged at t = {fmt(x.diverged_at)} s."]
    out = []
    if a is not None and a.ok:
        out.append(f"{case}: {EXTRAPOLATED} has {_steady_cmp(x, a)}, {_effort_cmp(x, a)}.")
    ce, ae = x.metrics.get("critic_error"), x.metrics.get("actor_error")
    ts = x.metrics.get("weight_settle_time")
    s = (f"{case}: its weights settle after {fmt(ts)} s and end at ‖Ŵc−W*‖/‖W*‖ = {fmt(ce)}, "
         f"‖Ŵa−W*‖/‖W*‖ = {fmt(ae)}")
    below = x.metrics.get("actor_below_1pct")
    if below is not None and np.isfinite(below):
        s += f" (the actor stays within 1 % of W* from t = {fmt(below)} s)"
    if a is not None and a.ok:
        s += f"; the paper mode ends at {fmt(a.metrics.get('critic_error'))} and {fmt(a.metrics.get('actor_error'))}"
    out.append(s + ".")
    if r is not None and r.ok:
        out.append(f"{case}: against rise_lqr (RISE with W* fixed from the start) it has {_steady_cmp(x, r)}, {_effort_cmp(x, r)}.")
    return out


# ---------------------------------------------------------------------------
# the report


def render_report(
    by_case: Mapping[str, Sequence[Outcome]],
    figures: Mapping[str, Sequence[Figure]],
    *,
    seed: int,
    command: str = "",
    robustness: Optional[Sequence[str]] = None,
) -> str:
    """The text of report.md (``robustness``: lines of the sweep section, if any)."""
    from . import __version__

    first = next(iter(by_case.values()))
    scn0 = first[0].scenario if first else None
    L: List[str] = []
    L.append("# Reproduction of Section 4 of the RISE-AC paper")
    L.append("")
    L.append(f"fmwr {__version__}, seed {seed}" + (f", {scn0.duration:g} s runs with dt = {scn0.dt:g} s" if scn0 else "")
             + ". Every number below is computed from these runs; the same numbers are in `metrics.json` and `metrics.csv`.")
    if command:
        L.append("")
        L.append(f"Regenerate with `{command}`.")
    L.append("")
    L.append("Controllers: " + "; ".join(f"`{oc.label}`: {DESCRIPTIONS.get(oc.label, oc.label)}" for oc in first) + ".")
    L.append("")
    L.append("Cases: **case1** — COM fixed at (0.15, 0.15) m, time-varying slip, no disturbance torque (Sec. 4.2.1); "
             "**case2** — COM path of eq. (44), payload Δm = 3 kg, Gaussian torque noise (std 1.5 N·m), slip (Sec. 4.2.2).")
    L.append("")
    # claims
    L.append("## The paper's claims")
    L.append("")
    cases = list(by_case)
    L.append("| claim | " + " | ".join(cases) + " |")
    L.append("|---|" + "---|" * len(cases))
    for n, title in ((1, "1. RISE-AC tracks more closely than Robust-based RL"),
                     (2, "2. … with less control effort"),
                     (3, "3. its weights converge within about 6 s")):
        L.append(f"| {title} | " + " | ".join(claim_cell(n, c, by_case[c]) for c in cases) + " |")
    L.append("")
    for heading, claim in (
        ("**Claim 1 — RISE-AC RL tracks more closely than Robust-based RL** (Figs. 3, 4a, 7, 8).", claim_tracking),
        ("**Claim 2 — … with less control effort** (Fig. 10: 1289 vs 1392 N·m·s in Case 2).", claim_effort),
        ("**Claim 3 — the actor and critic weights converge within about 6 s** (Figs. 5, 9).", claim_weights),
    ):
        L += [heading, ""] + ["- " + claim(case, ocs)[1] for case, ocs in by_case.items()] + [""]
    for title, per_case in (("What each part contributes (ablations)", ablations),
                            ("Where the learning mode stands", learning_mode)):
        items = [s for case, ocs in by_case.items() for s in per_case(case, ocs)]
        if items:
            L += [f"## {title}", ""] + ["- " + s for s in items] + [""]
    if robustness:
        L.extend(robustness)
        L.append("")
    # tables
    L.append("## Metrics")
    L.append("")
    L.append(f"RMSE over the run and over the steady part t ≥ {T_STEADY:g} s (the whole run if shorter); "
             "H = ∫Σ|τi|dt; weight settle = time after which Ŵc and Ŵa stay within 5 % of their final values; "
             "critic/actor error = final ‖Ŵ−W*‖/‖W*‖ (— = no weights).")
    for case, ocs in by_case.items():
        L.append("")
        L.append(f"### {case}")
        L.append("")
        L.append(markdown_table(ocs))
    L.append("")
    # figures
    L.append("## Figures")
    for case, figs in figures.items():
        if not figs:
            continue
        L.append("")
        L.append(f"### {case}")
        for f in figs:
            L.append("")
            tag = f" (paper {f.paper})" if f.paper else ""
            L.append(f"**{f.file}**{tag}: {f.caption}")
            L.append("")
            L.append(f"![{f.file}]({f.file})")
    L.append("")
    return "\n".join(L)


#: Controllers of the robustness sweep in ``fmwr reproduce``.
ROBUST_CONTROLLERS: Tuple[str, ...] = ("rise_ac", "robust_rl", "rise_only", "rise_lqr", "rise_ac (extrapolated)")


def robustness(
    n: int,
    seed: int = 0,
    duration: Optional[float] = None,
    out_dir: Optional[Union[str, Path]] = None,
    progress: Optional[bool] = None,
) -> List[str]:
    """Case 2 perturbed ``n`` times (noise std, COM amplitude, payload, slip drawn per
    scenario, the same draws for every controller): how often the paper's claims hold
    run by run. Writes ``robustness.csv`` into ``out_dir``; returns the report lines."""
    from .sweep import Uniform, sweep

    vary = {"noise_std": Uniform(0.5, 2.5), "com_scale": Uniform(0.5, 1.3), "payload": Uniform(0.0, 4.0),
            "slip": Uniform(0.05, 0.15)}
    base = as_scenario("case2")
    if duration is not None:
        base = base.replace(duration=float(duration))
    ctrls = parse_controllers(list(ROBUST_CONTROLLERS))
    table = sweep(base, ctrls, n=n, seed=seed, vary=vary, progress=progress)
    col = {k: np.asarray(v) for k, v in table.items()}
    if out_dir is not None:
        with open(Path(out_dir) / "robustness.csv", "w", newline="", encoding="utf-8") as f:
            w = csv.writer(f)
            w.writerow(list(col))
            for i in range(len(col["run"])):
                w.writerow([_jsonable(col[k][i].item() if hasattr(col[k][i], "item") else col[k][i]) for k in col])
    labels = col["controller"]
    pos = np.hypot(col["rmse_steady_x"], col["rmse_steady_y"])
    L = ["## Robustness: Case 2 perturbed", "",
         f"{n} scenarios around Case 2 (sweep seed {seed}): noise std ~ U(0.5, 2.5) N·m, COM path × U(0.5, 1.3), "
         "payload amplitude ~ U(0, 4) kg, mean slip ~ U(0.05, 0.15); each scenario runs every controller with the "
         "same noise. Steady position RMSE = √(RMSE_x² + RMSE_y²) over t ≥ 20 s (the whole run if shorter); "
         "`robustness.csv` has every row.", "",
         "| controller | runs ok | steady pos. RMSE median (m) | 90 % (m) | effort H median (N·m·s) | 90 % (N·m·s) |",
         "|---|---:|---:|---:|---:|---:|"]
    per: Dict[str, Tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    for lab in ROBUST_CONTROLLERS:
        m = labels == lab
        ok = col["ok"][m].astype(bool)
        p, h = pos[m], col["effort"][m]
        per[lab] = (ok, p, h)
        if ok.any():
            L.append(f"| {lab} | {ok.sum()}/{m.sum()} | {fmt(np.median(p[ok]))} | {fmt(np.quantile(p[ok], 0.9))} | "
                     f"{fmt(np.median(h[ok]))} | {fmt(np.quantile(h[ok], 0.9))} |")
        else:
            L.append(f"| {lab} | 0/{m.sum()} | — | — | — | — |")
    failed = [(lab, int((~ok).sum())) for lab, (ok, _, _) in per.items() if (~ok).any()]
    if failed:
        L += ["", "Diverged: " + "; ".join(f"{lab} in {k} of {n} scenarios" for lab, k in failed)
              + (" (with Table 1 gains the D1 term of (47) makes the paper-mode loop sensitive; see docs/algorithm.md)"
                 if any(lab in ("rise_ac", "robust_rl") for lab, _ in failed) else "") + "."]
    a, b = per["rise_ac"], per["robust_rl"]
    both = a[0] & b[0]
    if both.any():
        closer = float(np.mean(a[1][both] < b[1][both]))
        cheaper = float(np.mean(a[2][both] < b[2][both]))
        L += ["", f"Run by run (the {both.sum()} scenarios where both ran): RISE-AC tracks more closely than "
              f"Robust-based RL in **{closer:.0%}** of them (claim 1) and uses less effort in **{cheaper:.0%}** (claim 2)."]
    return L


def reproduce(
    out_dir: Union[str, Path] = "fmwr_reproduce",
    *,
    seed: int = 0,
    duration: Optional[float] = None,
    controllers: Optional[Sequence[Union[str, Controller]]] = None,
    cases: Sequence[Union[str, Scenario]] = CASES,
    dpi: int = 150,
    progress: Optional[bool] = None,
    command: str = "",
    workers: Optional[int] = None,
    sweep_runs: int = 50,
) -> Path:
    """Run every case for every controller, write the figures (PNG), ``metrics.json``,
    ``metrics.csv`` and ``report.md`` into ``out_dir``; returns the report's path.

    Args:
        seed: the noise seed of every run.
        duration: run length (s); default the cases' 50 s.
        controllers: names / Controllers (default :data:`DEFAULT_CONTROLLERS`).
        progress: draw a bar on stderr (None: only on a terminal).
        workers: processes drawing the figures (default :func:`default_workers`).
        sweep_runs: scenarios of the robustness sweep around Case 2 (0: none).

    Raises:
        ValueError: an unknown controller or an invalid duration/seed.
    """
    from .progress import Progress

    ctrls = parse_controllers(list(controllers) if controllers is not None else list(DEFAULT_CONTROLLERS))
    scns = []
    for c in cases:
        s = as_scenario(c)
        if duration is not None:
            s = s.replace(duration=float(duration))
        scns.append(s)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    by_case: Dict[str, List[Outcome]] = {}
    figs: Dict[str, List[Figure]] = {}
    per_case_figs = 13
    total = len(scns) * (len(ctrls) + per_case_figs)
    with Progress(total, "fmwr reproduce", enabled=progress) as bar:
        for s in scns:
            bar.set_note(f"{s.name}: simulating")
            ocs = run_case(s, ctrls, seed, on_done=lambda oc: bar.update(note=f"{oc.scenario.name} {oc.label}"))
            by_case[s.name] = ocs
            done_before = bar.done
            figs[s.name] = case_figures(ocs, out, dpi=dpi, on_figure=lambda n: bar.update(note=n), workers=workers)
            # keep the bar's total honest when a case has fewer figures
            bar.update(max(per_case_figs - (bar.done - done_before), 0), note=f"{s.name} done")
            for oc in ocs:
                oc.drop_arrays()
    from . import __version__

    meta: Dict[str, Any] = {
        "fmwr_version": __version__,
        "seed": seed,
        "duration": scns[0].duration if scns else None,
        "dt": scns[0].dt if scns else None,
        "controllers": [c.label for c in ctrls],
        "cases": [s.name for s in scns],
    }
    write_metrics(out, [oc for ocs in by_case.values() for oc in ocs], meta)
    rob = robustness(sweep_runs, seed=seed, duration=duration, out_dir=out, progress=progress) if sweep_runs > 0 else None
    text = render_report(by_case, figs, seed=seed, command=command, robustness=rob)
    p = out / "report.md"
    p.write_text(text, encoding="utf-8")
    return p


__all__ = [
    "CASES",
    "DEFAULT_CONTROLLERS",
    "Outcome",
    "case_figures",
    "claim_effort",
    "claim_tracking",
    "claim_weights",
    "markdown_table",
    "parse_controller",
    "parse_controllers",
    "render_report",
    "reproduce",
    "run_case",
    "text_table",
    "write_metrics",
]
