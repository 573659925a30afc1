"""Deliberately broken devices: each breaks one rule of ``docs/rig-protocol.md``, and names the
conformance check that must catch it (the tests require it to).

>>> from pendcon_course.rig.conformance.broken import VARIANTS
>>> VARIANTS["ignores_watchdog"].caught_by
'watchdog'

:func:`emulator` serves one of them on a loopback port exactly like the real emulator.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..device import Device
from ..emulator import Emulator

__all__ = ["VARIANTS", "Variant", "emulator"]


class IgnoresWatchdog(Device):
    """Never trips the watchdog (section 7.6)."""

    def tick(self, now):
        self.last_contact = now
        return super().tick(now)


class AppliesNan(Device):
    """ACKs a non-finite SET_VOLTAGE and keeps driving the previous output (section 7.3)."""

    def set_voltage(self, u, ref=-1):
        if not math.isfinite(u):
            return
        super().set_voltage(u, ref)


class ArmsWhileRunning(Device):
    """Accepts ARM during an experiment, so its limits change mid-run (section 7.2)."""

    def arm(self, now, *args, **kw):
        exp, self.exp = self.exp, None
        try:
            super().arm(now, *args, **kw)
        finally:
            self.exp = exp


class PlacesWhileArmed(Device):
    """Moves the simulated pendulum while armed (section 7.10)."""

    def place(self, equilibrium):
        armed, self.armed = self.armed, False
        try:
            super().place(equilibrium)
        finally:
            self.armed = armed


class EstopLosesLastSample(Device):
    """Ends an experiment at once on a command, so its u = 0 sample is not in the buffer (5.4)."""

    def _finish(self, reason, fault):
        self._end(reason, fault)


class RefusesPiF32(Device):
    """Compares angle_limit with pi in double precision: pi sent as f32 is refused (7.2)."""

    def arm(self, now, watchdog=0.1, u_limit=None, angle_limit=1.0):
        if angle_limit > math.pi:
            from ..device import DeviceError
            raise DeviceError(6, f"ARM: angle_limit {angle_limit} rad outside (0, pi]")
        super().arm(now, watchdog, u_limit, angle_limit)


class TripsUpright(Device):
    """Measures the angle limit from hanging whatever ARM saw: e-stops when armed upright (7.4)."""

    def arm(self, *a, **kw):
        super().arm(*a, **kw)
        self.ref_phi = self.ref_delta = 0.0


class IgnoresAngleLimit(Device):
    """Never checks the angle limit (7.4)."""

    def tick(self, now):
        limit, self.angle_limit = self.angle_limit, float("inf")
        try:
            return super().tick(now)
        finally:
            self.angle_limit = limit


@dataclass
class Variant:
    doc: str
    caught_by: str
    device: type | None = None
    emulator_kw: dict = field(default_factory=dict)


VARIANTS = {
    "ignores_watchdog": Variant(IgnoresWatchdog.__doc__, "watchdog", IgnoresWatchdog),
    "applies_nan": Variant(AppliesNan.__doc__, "nan-zeroes-output", AppliesNan),
    "forgets_latch_on_reconnect": Variant("Reboots on every connection, forgetting the disconnect "
                                          "latch and the buffer (section 1.4).",
                                          "latch-survives-reconnect",
                                          emulator_kw={"reboot_on_connect": True}),
    "executes_duplicates": Variant("Executes a resent command again (section 3.2).",
                                   "duplicate-not-rerun", emulator_kw={"dedup": False}),
    "accepts_second_host": Variant("Lets a second host take over (section 1.2).", "single-host",
                                   emulator_kw={"single_host": False}),
    "arms_while_running": Variant(ArmsWhileRunning.__doc__, "arm-while-running", ArmsWhileRunning),
    "places_while_armed": Variant(PlacesWhileArmed.__doc__, "sim-place", PlacesWhileArmed),
    "estop_loses_last_sample": Variant(EstopLosesLastSample.__doc__, "estop-ends-with-zero-sample",
                                       EstopLosesLastSample),
    "refuses_pi_f32": Variant(RefusesPiF32.__doc__, "arm-answers", RefusesPiF32),
    "trips_upright": Variant(TripsUpright.__doc__, "up-up-reference", TripsUpright),
    "ignores_angle_limit": Variant(IgnoresAngleLimit.__doc__, "angle-limit", IgnoresAngleLimit),
}
"""Every broken device, by name."""


def emulator(name: str, seed: int = 3) -> Emulator:
    """The emulator serving the broken device ``name`` (not started)."""
    v = VARIANTS[name]
    factory = (lambda pend, ts: v.device(pend, ts)) if v.device is not None else None
    return Emulator(0, seed=seed, device_factory=factory, **v.emulator_kw)
