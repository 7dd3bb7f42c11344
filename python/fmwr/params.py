"""Robot parameters (Section 4.1 of the paper as defaults), SI units."""
from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from typing import Any, Dict

from . import _fmwr


@dataclass(frozen=True)
class RobotParams:
    """Physical parameters of the robot.

    Every field is settable by keyword; values are checked when the object is
    made (``ValueError`` names the field and its valid range).

    Attributes:
        mb: body mass incl. manipulator, kg (> 0). Nominal for the controllers.
        mw: mass of one wheel, kg (> 0).
        a: half wheelbase, m (> 0): wheels at x = ±a.
        b: half track, m (> 0): wheels at y = ±b.
        r: wheel radius, m (> 0).
        Ib: body yaw inertia about its COM, kg·m² (> 0).
        Iw: wheel spin inertia, kg·m² (> 0).
        g: gravity, m/s² (> 0).
        m33: ``"exact"`` (wheel masses at their positions) or ``"paper"`` (the
            paper's printed yaw inertia).
    """

    mb: float = 12.0
    mw: float = 0.313
    a: float = 0.2
    b: float = 0.3
    r: float = 0.0508
    Ib: float = 0.5
    Iw: float = 4.0378e-4
    g: float = 9.8
    m33: str = "exact"

    def __post_init__(self) -> None:
        _fmwr.validate_params(self.to_dict())

    @property
    def L(self) -> float:
        """Yaw lever arm ``a + b`` (m)."""
        return self.a + self.b

    def to_dict(self) -> Dict[str, Any]:
        """Plain dict (for the extension and for TOML)."""
        return asdict(self)

    def replace(self, **changes: Any) -> "RobotParams":
        """A copy with some fields changed."""
        return replace(self, **changes)
