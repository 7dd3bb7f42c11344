"""Signals of time for the COM path, the body mass and the slip level.

Each profile is one of :class:`Constant`, :class:`Sinusoids` (a sum of
``amplitude · sin(omega t + phase)`` terms, at most 8) or :class:`Samples`
(values on a time grid, joined by a C¹ cubic and held outside it). Their first
two derivatives are exact, which the moving-COM terms of the plant need.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Dict, List, Sequence, Tuple, Union

import numpy as np


@dataclass(frozen=True)
class Constant:
    """A constant value."""

    value: float

    def to_dict(self) -> Dict[str, Any]:
        return {"kind": "sines", "offset": float(self.value), "terms": []}

    def __call__(self, t: Any) -> np.ndarray:
        return np.full(np.shape(t), float(self.value))


@dataclass(frozen=True)
class Sinusoids:
    """``offset + Σ amplitude · sin(omega t + phase)``.

    ``terms`` holds ``(amplitude, omega [rad/s], phase [rad])`` triples; use
    :meth:`cos` for cosine terms (phase π/2).
    """

    offset: float = 0.0
    terms: Tuple[Tuple[float, float, float], ...] = field(default_factory=tuple)

    @staticmethod
    def sin(amplitude: float, omega: float) -> Tuple[float, float, float]:
        """A sine term."""
        return (float(amplitude), float(omega), 0.0)

    @staticmethod
    def cos(amplitude: float, omega: float) -> Tuple[float, float, float]:
        """A cosine term."""
        return (float(amplitude), float(omega), math.pi / 2)

    def to_dict(self) -> Dict[str, Any]:
        return {"kind": "sines", "offset": float(self.offset), "terms": [list(map(float, t)) for t in self.terms]}

    def __call__(self, t: Any) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        out = np.full(t.shape, float(self.offset))
        for a, w, p in self.terms:
            out = out + a * np.sin(w * t + p)
        return out


@dataclass(frozen=True)
class Samples:
    """Values ``v`` at strictly increasing times ``t`` (s), at least two."""

    t: Sequence[float]
    v: Sequence[float]

    def to_dict(self) -> Dict[str, Any]:
        return {"kind": "samples", "t": [float(x) for x in self.t], "v": [float(x) for x in self.v]}

    def __call__(self, t: Any) -> np.ndarray:
        return np.interp(t, np.asarray(self.t, float), np.asarray(self.v, float))


Profile = Union[Constant, Sinusoids, Samples]


def as_profile(value: Any, name: str) -> Profile:
    """Accept a profile, a number (constant) or a dict as written in TOML."""
    if isinstance(value, (Constant, Sinusoids, Samples)):
        return value
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return Constant(float(value))
    if isinstance(value, dict):
        kind = value.get("kind")
        if kind == "constant":
            return Constant(float(value["value"]))
        if kind == "sinusoids":
            return Sinusoids(float(value.get("offset", 0.0)), tuple(tuple(map(float, t)) for t in value.get("terms", [])))  # type: ignore[misc]
        if kind == "samples":
            return Samples(list(value["t"]), list(value["v"]))
    raise ValueError(f"{name} must be a number, Constant, Sinusoids or Samples (got {value!r})")


def profile_to_toml(p: Profile) -> Dict[str, Any]:
    """A TOML-friendly dict of a profile (inverse of :func:`as_profile`)."""
    if isinstance(p, Constant):
        return {"kind": "constant", "value": float(p.value)}
    if isinstance(p, Sinusoids):
        return {"kind": "sinusoids", "offset": float(p.offset), "terms": [list(map(float, t)) for t in p.terms]}
    return {"kind": "samples", "t": [float(x) for x in p.t], "v": [float(x) for x in p.v]}


def profile_bound(p: Profile) -> float:
    """An upper bound of |p(t)|."""
    if isinstance(p, Constant):
        return abs(p.value)
    if isinstance(p, Sinusoids):
        return abs(p.offset) + sum(abs(t[0]) for t in p.terms)
    return float(np.max(np.abs(np.asarray(p.v, float))))


__all__: List[str] = ["Constant", "Sinusoids", "Samples", "Profile", "as_profile"]
