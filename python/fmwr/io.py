"""Study files: a scenario, a controller with its gains and a seed, as TOML.

A study file looks like::

    [study]
    controller = "rise_ac"
    seed = 0

    [gains]
    ks = 50.0

    [scenario]
    name = "case1"
    duration = 50.0
    ...
    [scenario.params]
    mb = 12.0
    ...

:func:`save_study` writes every scenario field, so a saved study simulates to
the same arrays when loaded back. A hand-written file may be short:
``[scenario]`` may start from a preset with ``base = "case1"`` (or ``"case2"``)
and change only some fields; nested tables (``[scenario.params]`` …) are merged
into the preset's. Gains not given keep the controller's defaults (Table 1).

Reading uses :mod:`tomllib` (``tomli`` before Python 3.11); writing uses the
small writer :func:`dumps` below (strings, booleans, integers, floats including
``inf``/``nan``, arrays and nested tables).
"""
from __future__ import annotations

import json
import math
import re
import sys
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Tuple, Union

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from .controllers import Controller, as_controller
from .scenario import Scenario, as_scenario

PathLike = Union[str, Path]
#: Error raised by the TOML reader on malformed files.
TOMLDecodeError = tomllib.TOMLDecodeError
_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")
_STUDY_KEYS = {"controller", "seed", "fmwr_version", "description"}


# ---------------------------------------------------------------------------
# TOML writer


def _key(k: str) -> str:
    if not isinstance(k, str):
        raise ValueError(f"TOML keys must be strings (got {k!r})")
    return k if _BARE_KEY.match(k) else json.dumps(k, ensure_ascii=False)


def _value(v: Any, where: str) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)  # shortest repr: round-trips exactly
    if isinstance(v, str):
        # JSON string escapes (\" \\ \n \t \uXXXX ...) are valid TOML basic-string escapes
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x, where) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{" + ", ".join(f"{_key(k)} = {_value(x, where + '.' + k)}" for k, x in v.items()) + "}"
    try:  # numpy scalars
        import numpy as np

        if isinstance(v, np.generic):
            return _value(v.item(), where)
    except ImportError:  # pragma: no cover
        pass
    raise ValueError(f"cannot write {where} = {v!r} ({type(v).__name__}) to TOML")


def _table(out: List[str], path: List[str], d: Mapping[str, Any]) -> None:
    scalars = [(k, v) for k, v in d.items() if not isinstance(v, Mapping)]
    tables = [(k, v) for k, v in d.items() if isinstance(v, Mapping)]
    if path and (scalars or not tables):
        if out:
            out.append("")
        out.append("[" + ".".join(_key(p) for p in path) + "]")
    for k, v in scalars:
        if v is None:
            continue  # TOML has no null: a missing key means "default"
        out.append(f"{_key(k)} = {_value(v, '.'.join(path + [k]))}")
    for k, v in tables:
        _table(out, path + [k], v)


def dumps(d: Mapping[str, Any], header: Optional[str] = None) -> str:
    """``d`` as TOML text: nested mappings become ``[a.b]`` tables, ``None`` values are
    left out. ``header`` becomes leading ``#`` comment lines."""
    out: List[str] = []
    if header:
        out.extend("# " + line if line else "#" for line in header.splitlines())
        out.append("")
    body: List[str] = []
    _table(body, [], d)
    return "\n".join(out + body) + "\n"


def loads(text: str) -> Dict[str, Any]:
    """Parse TOML text (``ValueError`` with the reader's message if malformed)."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"invalid TOML: {e}") from None


def load_toml(path: PathLike) -> Dict[str, Any]:
    """Read a TOML file. Raises ``FileNotFoundError`` or ``ValueError`` (malformed)."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"no such file: {p}")
    try:
        return tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{p}: invalid TOML: {e}") from None
    except UnicodeDecodeError as e:
        raise ValueError(f"{p}: not a UTF-8 text file ({e})") from None


# ---------------------------------------------------------------------------
# studies


def _merge(base: Dict[str, Any], changes: Mapping[str, Any]) -> Dict[str, Any]:
    out = dict(base)
    for k, v in changes.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), Mapping) and "kind" not in v:
            out[k] = _merge(dict(out[k]), v)
        else:
            out[k] = v
    return out


def scenario_from_toml(d: Mapping[str, Any]) -> Scenario:
    """A Scenario from a ``[scenario]`` table (optionally ``base = "case1"|"case2"``).

    Raises:
        ValueError: an unknown or invalid field (the message names it).
    """
    d = dict(d)
    base = d.pop("base", None)
    if base is not None:
        if not isinstance(base, str):
            raise ValueError(f"scenario.base must be 'case1' or 'case2' (got {base!r})")
        d = _merge(Scenario.named(base).to_toml_dict(), d)
    try:
        return Scenario.from_toml_dict(d)
    except TypeError as e:  # an unknown key in a nested table (params, wheel_ground, reference)
        raise ValueError(f"invalid scenario: {_type_error_message(e)}") from None


def _type_error_message(e: TypeError) -> str:
    m = re.search(r"(\w+)\.__init__\(\) got an unexpected keyword argument '(\w+)'", str(e))
    if m:
        return f"unknown field {m.group(2)!r} in {m.group(1)}"
    return str(e)


def study_to_toml(scenario: Union[Scenario, str], controller: Union[Controller, str], seed: int = 0) -> str:
    """The TOML text of a study (see the module docstring)."""
    from . import __version__

    scn = as_scenario(scenario)
    ctrl = as_controller(controller)
    if isinstance(seed, bool) or not isinstance(seed, int) or not (0 <= seed < 2**64):
        raise ValueError(f"seed must be an integer in [0, 2**64) (got {seed!r})")
    doc: Dict[str, Any] = {
        "study": {"controller": ctrl.name, "seed": int(seed), "fmwr_version": __version__},
        "gains": dict(ctrl.gains),
        "scenario": scn.to_toml_dict(),
    }
    header = (
        f"fmwr study: {ctrl.label} on {scn.name}, seed {seed}.\n"
        "Run it with `fmwr run THIS_FILE`; units are SI (m, rad, s, kg, N, N·m)."
    )
    return dumps(doc, header=header)


def save_study(path: PathLike, scenario: Union[Scenario, str], controller: Union[Controller, str], seed: int = 0) -> Path:
    """Write a study (scenario + controller name + gains + seed) as TOML; returns the path."""
    p = Path(path)
    text = study_to_toml(scenario, controller, seed)
    p.write_text(text, encoding="utf-8")
    return p


def study_from_toml(doc: Mapping[str, Any], source: str = "study") -> Tuple[Scenario, Controller, int]:
    """``(Scenario, Controller, seed)`` from a parsed study document."""
    unknown = set(doc) - {"study", "gains", "scenario"}
    if unknown:
        raise ValueError(f"{source}: unknown table(s) {', '.join(sorted(unknown))}; expected [study], [gains], [scenario]")
    study = doc.get("study", {})
    if not isinstance(study, Mapping):
        raise ValueError(f"{source}: [study] must be a table")
    bad = set(study) - _STUDY_KEYS
    if bad:
        raise ValueError(f"{source}: unknown key(s) in [study]: {', '.join(sorted(bad))}; valid: {', '.join(sorted(_STUDY_KEYS))}")
    name = study.get("controller", "rise_ac")
    seed = study.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not (0 <= seed < 2**64):
        raise ValueError(f"{source}: study.seed must be an integer in [0, 2**64) (got {seed!r})")
    gains = doc.get("gains", {})
    if not isinstance(gains, Mapping):
        raise ValueError(f"{source}: [gains] must be a table")
    scn_table = doc.get("scenario", {"base": "case1"})
    if isinstance(scn_table, str):
        scn_table = {"base": scn_table}
    if not isinstance(scn_table, Mapping):
        raise ValueError(f"{source}: [scenario] must be a table or a preset name")
    try:
        scn = scenario_from_toml(scn_table)
    except ValueError as e:
        raise ValueError(f"{source}: {e}") from None
    if not isinstance(name, str):
        raise ValueError(f"{source}: study.controller must be a string (got {name!r})")
    try:
        ctrl = Controller(name, **dict(gains))
    except ValueError as e:
        raise ValueError(f"{source}: {e}") from None
    return scn, ctrl, int(seed)


def load_study(path: PathLike) -> Tuple[Scenario, Controller, int]:
    """Read a study file written by :func:`save_study` (or by hand).

    Returns:
        ``(Scenario, Controller, seed)``.

    Raises:
        FileNotFoundError: no such file.
        ValueError: malformed TOML or an unknown/invalid field (the message names it).
    """
    doc = load_toml(path)
    return study_from_toml(doc, source=str(path))


__all__ = [
    "dumps",
    "load_study",
    "load_toml",
    "loads",
    "save_study",
    "scenario_from_toml",
    "study_from_toml",
    "study_to_toml",
]
