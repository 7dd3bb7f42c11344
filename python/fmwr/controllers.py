"""Controllers by name, with Table 1 of the paper as their defaults.

=================  ==================================================================
name               what it is
=================  ==================================================================
``rise_ac``        the paper's RISE-based online actor–critic (Table 1, RISE-AC)
``robust_rl``      the paper's baseline: actor–critic with the robust cost, no RISE
``ac_only``        RISE-AC's actor–critic without RISE (ablation)
``rise_only``      feed-forward + RISE, no learning (ablation)
``rise_lqr``       RISE + the fixed ideal (discounted Riccati) policy ``W*``
``lqr``            the fixed ``W*`` policy without RISE
``computed_torque`` nominal feedback linearisation with PD gains
=================  ==================================================================

Pass ``learning="extrapolated"`` to an actor–critic controller for the learning
mode (Bellman-error extrapolation; docs/learning.md). Its defaults live in the
Rust core (``ControllerSpec::extrapolated``): N = 21 points in ±0.5 per coordinate,
forgetting 15 /s, ``Ŵc = Ŵa = 0`` at start, ``eta_a1 = 8``, ``eta_a2 = 1e-4``, no D1
cross term, the admissibility guard on.
"""
from __future__ import annotations

from typing import Any, Dict, List, Optional

from . import _fmwr

#: Controller names, in table order.
NAMES: List[str] = list(_fmwr.controller_names())

#: Controllers with an online actor–critic.
LEARNING_CONTROLLERS = ("rise_ac", "robust_rl", "ac_only")

#: Table 1 of the paper, per controller (documentation; the Rust core holds the same values).
TABLE1: Dict[str, Dict[str, Any]] = {
    "robust_rl": {"R": 1.0, "Q": 10.0, "gamma": 1e-3, "eta_c": 2.3, "eta_a1": 8.0, "eta_a2": 1e-3, "beta": 1e-3, "nu": 1e-3, "eta_a": 1e-3},
    "rise_ac": {
        "R": 1.0, "Q": 10.0, "gamma": 0.5, "eta_c": 0.08, "eta_a1": 0.2, "eta_a2": 50.0, "beta": 1e-3, "nu": 1e-3,
        "eta_a": 0.08, "lambda1": 4.0, "lambda2": 50.0, "beta1": 6.0, "ks": 100.0,
    },
}


class Controller:
    """A named controller with gains (validated on construction).

    Example::

        fmwr.Controller("rise_ac", ks=50.0)
        fmwr.Controller("rise_ac", learning="extrapolated", n_points=21)
    """

    def __init__(self, name: str, **gains: Any) -> None:
        if name not in NAMES:
            raise ValueError(f"controller must be one of {', '.join(NAMES)} (got {name!r})")
        gains = dict(gains)
        self.name = name
        self.gains: Dict[str, Any] = gains
        _fmwr.validate_controller(self.to_dict())

    @property
    def label(self) -> str:
        """Name for legends: ``rise_ac`` or ``rise_ac (extrapolated)``."""
        return self.name + (" (extrapolated)" if self.gains.get("learning") == "extrapolated" else "")

    def with_gains(self, **gains: Any) -> "Controller":
        """A copy with some gains changed."""
        return Controller(self.name, **{**self.gains, **gains})

    def to_dict(self) -> Dict[str, Any]:
        d: Dict[str, Any] = {"name": self.name}
        for k, v in self.gains.items():
            d[k] = list(v) if isinstance(v, tuple) and k != "w0" else v
        return d

    def __repr__(self) -> str:
        g = ", ".join(f"{k}={v!r}" for k, v in self.gains.items())
        return f"Controller({self.name!r}{', ' if g else ''}{g})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Controller) and other.name == self.name and other.gains == self.gains


def as_controller(c: Any, gains: Optional[Dict[str, Any]] = None) -> Controller:
    """A Controller from a name or a Controller, with extra gains."""
    gains = gains or {}
    if isinstance(c, Controller):
        return c.with_gains(**gains) if gains else c
    if isinstance(c, str):
        return Controller(c, **gains)
    raise ValueError(f"controller must be a name ({', '.join(NAMES)}) or a fmwr.Controller (got {type(c).__name__})")


def valid_gains(name: str) -> List[str]:
    """Gain names a controller accepts."""
    return list(_fmwr.valid_gains(name))
