"""Reference trajectories (autonomous systems ``ẋr = hr(xr)``)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, Tuple, Union

Heading = Union[str, float]


@dataclass(frozen=True)
class Circle:
    """``(cx + R cos θ, cy + R sin θ)``, ``θ = omega t + phase``.

    Attributes:
        radius: m (> 0). omega: rad/s (sign = direction). center: m.
        phase: rad. heading: ``"tangent"`` (default, the robot turns) or a fixed angle in rad.
    """

    radius: float = 1.0
    omega: float = 0.5
    center: Tuple[float, float] = (0.0, 0.0)
    phase: float = 0.0
    heading: Heading = "tangent"

    def to_dict(self) -> Dict[str, Any]:
        return {
            "kind": "circle",
            "radius": float(self.radius),
            "omega": float(self.omega),
            "center": [float(c) for c in self.center],
            "phase": float(self.phase),
            "heading": self.heading if isinstance(self.heading, str) else float(self.heading),
        }


@dataclass(frozen=True)
class FigureEight:
    """1:2 Lissajous ``(cx + A sin ωt, cy + (A/2) sin 2ωt)``; heading tangent or fixed."""

    amplitude: float = 1.0
    omega: float = 0.4
    center: Tuple[float, float] = (0.0, 0.0)
    heading: Heading = "tangent"

    def to_dict(self) -> Dict[str, Any]:
        return {
            "kind": "figure_eight",
            "amplitude": float(self.amplitude),
            "omega": float(self.omega),
            "center": [float(c) for c in self.center],
            "heading": self.heading if isinstance(self.heading, str) else float(self.heading),
        }


Reference = Union[Circle, FigureEight]


def reference_from_dict(d: Dict[str, Any]) -> Reference:
    d = dict(d)
    kind = d.pop("kind", None)
    if "center" in d:
        d["center"] = tuple(d["center"])
    if kind == "circle":
        return Circle(**d)
    if kind == "figure_eight":
        return FigureEight(**d)
    raise ValueError(f"reference.kind must be 'circle' or 'figure_eight' (got {kind!r})")


