"""What a GRBL client asks the machine about itself: ``$$``, ``$I``, ``$#`` and ``$G``.

A mixin of ``rig.gantry.grbl.GrblClient`` (it needs ``command``, ``port`` and the
``settings``/``frame``/``origin`` attributes): the settings, the build, the coordinate
convention they imply, and the work offsets.
"""

from __future__ import annotations

import logging

from rig.gantry.grbl_frame import MachineFrame
from rig.gantry.grbl_replies import GrblProtocolError

log = logging.getLogger("rig.gantry.grbl")


class MachineQueries:
    """``$`` queries of the machine's state (see the module docstring)."""

    def read_settings(self) -> dict[int, float]:
        """``$$`` parsed into {N: value} (kept in ``settings``)."""
        out: dict[int, float] = {}
        for m in self.command("$$"):
            if m.startswith("$") and "=" in m:
                k, v = m[1:].split("=", 1)
                try:
                    out[int(k)] = float(v)
                except ValueError:
                    raise GrblProtocolError(f"{self.port}: garbled setting line {m!r}") from None
        self.settings = out
        return out

    def build_info(self) -> tuple[str, str]:
        """``$I``: (version, build options), e.g. ("1.1h.20190825", "VZ"). Options per
        build_option_codes_en_US.csv (Z: homing force origin)."""
        ver = opt = ""
        for m in self.command("$I"):
            if m.startswith("[VER:"):
                ver = m[5:-1].split(":")[0]
            elif m.startswith("[OPT:"):
                opt = m[5:-1].split(",")[0]
        return ver, opt

    def read_frame(self, settings: dict[int, float] | None = None) -> MachineFrame:
        """Detect the coordinate convention (``$22``, ``$23``, ``$27``, ``$130``/``$131``, ``$I``),
        keep it in ``frame`` and set ``origin`` to its table corner."""
        s = settings if settings is not None else (self.settings or self.read_settings())
        _, opt = self.build_info()
        frame = MachineFrame(force_origin="Z" in opt, homing_dir_mask=int(s.get(23, 0)), homing=bool(s.get(22, 0)),
                             travel=(float(s[130]), float(s[131])), pull_off=float(s.get(27, 1.0)))
        self.frame = frame
        self.origin = frame.low
        log.info("%s: %s", self.port, frame.describe())
        return frame

    def read_offsets(self) -> dict[str, tuple[float, ...]]:
        """``$#`` as {"G54": (x, y, z), ..., "G92": ...}, and the active system from ``$G`` as "active"."""
        out: dict[str, tuple[float, ...]] = {}
        for m in self.command("$#"):
            key, sep, val = m[1:-1].partition(":")
            if m.startswith("[G") and sep:
                try:
                    out[key] = tuple(float(v) for v in val.split(",")[:3])
                except ValueError:
                    raise GrblProtocolError(f"{self.port}: garbled offset line {m!r}") from None
        active = "G54"
        for m in self.command("$G"):
            if m.startswith("[GC:"):
                active = next((w for w in m[4:-1].split() if w in ("G54", "G55", "G56", "G57", "G58", "G59")), active)
        out["active"] = active  # type: ignore[assignment]
        return out

    def work_offset(self) -> tuple[float, float, float]:
        """WCO = the active G54-G59 + G92 (mm), read now."""
        o = self.read_offsets()
        g5x, g92 = o.get(o["active"], (0.0, 0.0, 0.0)), o.get("G92", (0.0, 0.0, 0.0))
        return tuple(float(a) + float(b) for a, b in zip(g5x, g92))
