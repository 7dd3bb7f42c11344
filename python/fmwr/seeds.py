"""Seed derivation of the Rust core (``fmwr_core::rng``), ported exactly, so Python
code can reproduce the seed of any run: ``derive_seed(seed, i)`` is the seed of
stream ``i`` of a family seeded by ``seed`` (1: a run's noise, 2: its
extrapolation points, 3: a sweep's draws)."""
from __future__ import annotations

from typing import Tuple

MASK = (1 << 64) - 1


def splitmix64(state: int) -> Tuple[int, int]:
    """One SplitMix64 step: ``(new state, output)``, both in ``[0, 2**64)``."""
    state = (state + 0x9E3779B97F4A7C15) & MASK
    z = state
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
    return state, z ^ (z >> 31)


def derive_seed(seed: int, index: int) -> int:
    """``fmwr_core::rng::derive_seed``: the seed of stream ``index`` of the family ``seed``."""
    s = (seed ^ ((index * 0xD1B54A32D192ED03) & MASK)) & MASK
    s, _ = splitmix64(s)
    _, z = splitmix64(s)
    return z
