"""Realistic foreign logs from a randomly drawn rig: what another lab's pendubot would record.

Used by the tests that hide the truth from calibration, by the benchmark and to make the bundled
``data/foreign_other_lab.csv``. Nothing here is measured: every log is synthesized.

A *rig* is drawn around a START parameter set (:func:`draw_rig`): masses and lengths +-30 %, link
inertias x0.6-1.5, friction x0.3-3 at both joints, a geared rotor at D1 and a geared motor at D2 (on
link 1, passive or driven with a known torque), encoder zero offsets of a few counts. Each *log*
(:func:`record_log`) is a run of the rig's control computer: it starts moving (released from a
random state), samples at a jittered period (a non-real-time loop), commands a random multisine
torque or voltage at D1 and, optionally, a known torque at D2, and writes what its encoders read.

The truth is the course's own simulator (:class:`pendcon_course.simulate.Simulator`, the model the
reference rig uses, with the rig's rotors, gears, u2 and offsets), independent of calibration's
base-parameter model: its step is 1/:data:`FINE` of the sample period, the commands switch at the
jittered instants (resolved to that step) and the encoders are read there, quantised to whole counts
after 0.3 counts of analogue noise (as :class:`pendcon_course.refrig.ReferenceRig` reads them).

The foreign format (:func:`write_foreign`): columns ``time_s`` (jittered, starting at an arbitrary
clock value), ``q1_rad`` (= phi as measured), ``q2_rad`` (= -delta: the elbow encoder counts the
other way), ``cmd1`` (torque [N m] on a torque rig, volts on a voltage rig), ``tau2_Nm`` (the known
torque at D2). :func:`import_map` gives the ``import`` command's --map arguments for it.
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass, fields

import numpy as np
from .base import named_start

__all__ = ["draw_rig", "ForeignLog", "record_log", "record_closed_loop", "write_foreign", "import_map", "to_course",
           "FOREIGN_COLUMNS", "rig_parameters", "datasheet_start", "bundled_log", "write_bundled",
           "BUNDLED_MAP"]

FOREIGN_COLUMNS = ("time_s", "q1_rad", "q2_rad", "cmd1", "tau2_Nm")


def _rng(seed) -> np.random.Generator:
    """A generator seeded by an int or a tuple of ints and strings (strings through sha256, so the
    same tuple gives the same numbers in every process)."""
    parts = seed if isinstance(seed, tuple) else (seed,)
    ints = [int.from_bytes(hashlib.sha256(p.encode()).digest()[:4], "little") if isinstance(p, str)
            else int(p) for p in parts]
    return np.random.default_rng(ints)


def draw_rig(seed, start, input_kind: str = "torque") -> dict:
    """A random rig (named parameters, SI) around ``start`` (a PlantParameters or a dict).

    ``seed`` seeds everything drawn (an int or a tuple such as (purpose, draw)).
    """
    rng = _rng(seed)
    n = named_start(start)
    n = dict(n)
    for key in ("m1", "l1", "L", "m2", "l2"):
        n[key] = n[key] * rng.uniform(0.7, 1.3)
    for key in ("J1S", "J2S"):
        n[key] = n[key] * rng.uniform(0.6, 1.5)
    for key in ("r_phi_c", "r_phi_v", "r_psi_c", "r_psi_v"):
        n[key] = n[key] * rng.uniform(0.3, 3.0)
    n["gear1"] = float(rng.choice([-1, 1]) * rng.uniform(3.0, 15.0))
    n["J_rotor1"] = float(rng.uniform(2e-6, 2e-5))
    n["gear2"] = float(rng.choice([-1, 1]) * rng.uniform(3.0, 15.0))
    n["J_rotor2"] = float(rng.uniform(1e-6, 5e-6))
    res = n["encoder_resolution"]
    n["offset_phi"] = float(rng.uniform(-4.0, 4.0) * res)
    n["offset_delta"] = float(rng.uniform(-4.0, 4.0) * res)
    n["input"] = input_kind
    if input_kind == "torque":
        n["u_max"] = None
    return n


def rig_parameters(rig: dict, base=None):
    """The drawn rig as a :class:`~pendcon_course.parameters.PlantParameters` (``base`` gives the
    fields a rig dict does not hold; default the course's)."""
    from ..parameters import COURSE, PlantParameters
    base = COURSE if base is None else base
    names = {f.name for f in fields(PlantParameters)}
    return base.with_(**{k: v for k, v in rig.items() if k in names})


FINE = 50
"""Simulation steps per nominal sample period: the jittered instants are resolved to 1/50 of it."""


@dataclass
class ForeignLog:
    """One synthesized log: jittered ``t`` [s], measured ``phi_m``, ``delta_m`` [rad], ``cmd`` (D1 torque
    [N m] or voltage [V]), ``u2`` [N m]; ``sample_time`` the loop's nominal period [s]; ``t0`` the
    clock value of the first row; ``truth`` the rig's named parameters."""

    t: np.ndarray
    phi_m: np.ndarray
    delta_m: np.ndarray
    cmd: np.ndarray
    u2: np.ndarray
    sample_time: float
    t0: float
    truth: dict
    seed: object


def _multisine(rng, t, amplitude, w_lo=1.5, w_hi=25.0, n=6):
    w = np.exp(rng.uniform(np.log(w_lo), np.log(w_hi), n))
    ph = rng.uniform(0, 2 * np.pi, n)
    return amplitude * np.sum(np.sin(np.outer(t, w) + ph), axis=1) / np.sqrt(n / 2.0)


def record_log(rig: dict, seed, duration: float = 10.0, sample_time: float = 2.5e-3,
               jitter: float = 0.05, u2_on: bool = True, noise_counts: float = 0.3) -> ForeignLog:
    """Run the rig ``duration`` [s]: a multisine at D1 (and at D2 with ``u2_on``), from a random
    moving start; samples at ``sample_time`` [s] with a relative jitter of ``jitter`` (uniform, each
    period independently); encoders quantised to whole counts with ``noise_counts`` of analogue
    noise before it (as the course's reference rig does)."""
    from ..plant import Plant
    from ..simulate import Simulator
    rng = _rng(seed)
    n = int(round(duration / sample_time))
    fine = sample_time / FINE
    # a timer-driven loop: each sample late or early by up to jitter * sample_time, no drift
    e = np.concatenate([[0.0], rng.uniform(-jitter, jitter, n - 1)])
    idx = np.round((np.arange(n) + e) * FINE).astype(int)
    t = idx * fine
    p = rig_parameters(rig)
    torque = p.input == "torque"
    amp_t = 0.35 * p.a1                        # torque amplitude [N m]: swings of about a radian
    cmd = _multisine(rng, t, amp_t if torque else amp_t / p.k)
    if not torque and p.u_max is not None:
        cmd = np.clip(cmd, -1.5 * p.u_max, 1.5 * p.u_max)   # commands beyond the limit happen
    u2 = _multisine(rng, t, 0.25 * p.a2) if u2_on else np.zeros(n)
    x0 = np.array([rng.uniform(-1.0, 1.0), rng.uniform(-2.0, 2.0), 0.0, rng.uniform(-2.0, 2.0)])
    x0[2] = x0[0] + rng.uniform(-1.2, 1.2)
    # the loop's commands, held from each (jittered) sampling instant to the next
    hold = np.repeat(np.arange(n), np.diff(np.concatenate([idx, [idx[-1] + FINE]])))
    sim = Simulator(Plant.nominal(params=p), fine, x0=x0)
    res = sim.run(hold.size, u=cmd[hold], u2=u2[hold])
    res_enc = p.encoder_resolution

    def enc(a):
        return res_enc * np.floor((a + rng.normal(0.0, noise_counts * res_enc, a.shape)) / res_enc + 0.5)

    phi_m = enc(res.phi_meas[idx])
    delta_m = enc(res.delta_meas[idx])
    return ForeignLog(t, phi_m, delta_m, cmd, u2, float(sample_time), float(rng.uniform(100, 5000)),
                      dict(rig), seed)


def record_closed_loop(rig: dict, seed, controller, duration: float = 10.0, sample_time: float = 2.5e-3,
                       noise_counts: float = 0.3) -> ForeignLog:
    """The rig balanced at up-up by ``controller`` (u = K y, a StateSpace, e.g. a course design for the
    rig), pushed by a multisine input disturbance of 3 % of the gravity torque a1; sampled
    uniformly (a real-time loop). ``cmd`` is what the loop commanded (controller output plus the
    disturbance), as a rig logs it."""
    from ..plant import Plant
    from ..simulate import Simulator
    rng = _rng(seed)
    p = rig_parameters(rig)
    n = int(round(duration / sample_time))
    t = np.arange(n) * sample_time
    d = _multisine(rng, t, 0.03 * p.a1 / p.k, w_lo=1.0, w_hi=20.0)
    res_enc = p.encoder_resolution
    sim = Simulator(Plant.nominal(params=p), sample_time, controller, equilibrium="up-up", quantize=True,
                    noise_std=noise_counts * res_enc, seed=int(rng.integers(2 ** 31)), abort_angle=1.0)
    res = sim.run(n, d=d)
    m = res.t.size
    return ForeignLog(res.t, res.y_meas[:, 1], res.y_meas[:, 0], res.u, np.zeros(m), float(sample_time),
                      float(rng.uniform(100, 5000)), dict(rig), seed)


def write_foreign(path, log: ForeignLog, comments=()) -> None:
    """Write ``log`` in the foreign lab's format (see the module docstring); ``comments`` become
    leading ``#`` lines (the ``import`` command skips them)."""
    arr = np.column_stack([log.t + log.t0, log.phi_m, -log.delta_m, log.cmd, log.u2])
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        for line in comments:
            fh.write(f"# {line}\n")
        fh.write(",".join(FOREIGN_COLUMNS) + "\n")
        for row in arr:
            fh.write(f"{row[0]:.6f},{row[1]:.9g},{row[2]:.9g},{row[3]:.6g},{row[4]:.6g}\n")


def datasheet_start(rig, base=None):
    """START as an instructor has it before calibrating ``rig`` (a PlantParameters): the course's
    masses, lengths, inertias and friction (``base``, default the course's), but the rig's own gear
    ratios, input kind, input limit, PWM time constant and encoder resolution (datasheet values)."""
    from ..parameters import COURSE
    base = COURSE if base is None else base
    return base.with_(input=rig.input, gear1=rig.gear1, gear2=rig.gear2, u_max=rig.u_max,
                      T_pwm=rig.T_pwm, encoder_resolution=rig.encoder_resolution)


BUNDLED_SEED = ("other_lab", 2026)
"""Seed of the bundled log ``data/foreign_other_lab.csv``."""


def bundled_log(duration: float = 40.0, sample_time: float = 4e-3) -> ForeignLog:
    """The bundled foreign log: the bundled profile ``other_lab`` (a torque-commanded rig, elbow motor
    passive: its torque column is zero) run by the course's simulator for ``duration`` [s] at a
    jittered ``sample_time`` [s]."""
    from .. import rigs
    from .base import named_start
    rig = named_start(rigs.bundled("other_lab").parameters)
    return record_log(rig, BUNDLED_SEED, duration=duration, sample_time=sample_time, u2_on=False)


BUNDLED_HEADER = (
    "other lab pendubot log (synthetic): made by the PendCon course's reference simulator from its",
    "bundled rig profile 'other_lab' (pendcon_course/rigs/other_lab.toml) by",
    "pendcon_course.calibration.foreign.bundled_log(); not a real measurement. Columns: time_s [s],",
    "q1_rad lower link [rad], q2_rad elbow [rad, counted opposite to the course's delta],",
    "cmd1 commanded torque at D1 [N m], tau2_Nm elbow motor torque [N m] (passive: 0).")
"""The comment lines at the top of the bundled log (its metadata: what made it)."""


def write_bundled(path) -> None:
    """(Re)make ``data/foreign_other_lab.csv``: ``python -m pendcon_course.calibration.foreign PATH``."""
    write_foreign(path, bundled_log(), BUNDLED_HEADER)


BUNDLED_MAP = ["t=time_s", "phi=q1_rad", "delta=-q2_rad", "u=cmd1", "u2=tau2_Nm"]
"""``import --map`` for the bundled log (the same as :func:`import_map`; its tau2_Nm is zero: the
elbow motor is passive)."""


def import_map() -> list:
    """The ``import`` command's ``--map`` arguments for :func:`write_foreign`'s format."""
    return ["t=time_s", "phi=q1_rad", "delta=-q2_rad", "u=cmd1", "u2=tau2_Nm"]


def to_course(log: ForeignLog, name: str = "foreign.csv", experiment: str = "free"):
    """The log on the course's uniform grid (a ``dataio.Record``, ``# start: measured``): angles
    linearly interpolated, each input the one commanded nearest to the grid instant (zero-order
    hold), as the ``import`` command does."""
    from ..dataio import Record
    ts = log.sample_time
    n = int(np.floor(log.t[-1] / ts + 1e-9)) + 1
    tg = np.arange(n) * ts
    idx = np.clip(np.searchsorted(log.t, tg + 0.5 * ts, side="right") - 1, 0, log.t.size - 1)
    cols = {"t": tg, "u": log.cmd[idx], "phi": np.interp(tg, log.t, log.phi_m),
            "delta": np.interp(tg, log.t, log.delta_m), "u2": log.u2[idx]}
    meta = {"experiment": experiment, "equilibrium": "down-down", "sample_time": ts, "start": "measured",
            "description": "synthesized by pendcon_course.calibration.foreign (a randomly drawn rig); "
                           "not a real measurement"}
    return Record(meta, cols, name)


if __name__ == "__main__":  # pragma: no cover - regenerates the bundled log
    import sys
    write_bundled(sys.argv[1] if len(sys.argv) > 1 else "data/foreign_other_lab.csv")
