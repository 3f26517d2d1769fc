"""The machine's coordinate convention, as GRBL 1.1 reports it (``$22``, ``$23``, ``$I``)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class MachineFrame:
    """The machine's coordinate convention, detected from ``$$`` and ``$I``.

    grbl 1.1h (limits.c, system.c): homing sets each axis to −pull-off (``$23`` bit clear,
    homing to the positive end) or −travel + pull-off (bit set), so machine space is
    [−travel, 0]; built with ``HOMING_FORCE_SET_ORIGIN`` (``Z`` in ``[OPT:]``) homing sets 0,
    and an axis homing to its negative end has [0, travel]. Without homing (``$22=0``)
    positions count from power-up: [0, travel]. ``low`` is the machine position of the
    table frame's corner: table = MPos − low, and [0, travel] is machine space in it.
    """

    force_origin: bool
    homing_dir_mask: int
    homing: bool
    travel: tuple[float, float]
    pull_off: float = 1.0

    @property
    def low(self) -> tuple[float, float]:
        if not self.homing:
            return (0.0, 0.0)
        return tuple(0.0 if self.force_origin and self.homing_dir_mask >> i & 1 else -self.travel[i] for i in range(2))

    @property
    def convention(self) -> str:
        if not self.homing:
            return "power-up origin (homing off)"
        return "force-origin" if self.force_origin else "default (negative space)"

    def describe(self) -> str:
        lo = self.low
        axes = ", ".join(f"{a} [{lo[i]:g}, {lo[i] + self.travel[i]:g}] homing to its {'-' if self.homing_dir_mask >> i & 1 else '+'} end"
                         for i, a in enumerate("XY"))
        return f"{self.convention}, $23={self.homing_dir_mask}: machine space {axes}"
