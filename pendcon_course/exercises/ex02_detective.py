"""Exercise 02 "the detective": a rig with a hidden effect drawn for the student; the student records
experiments, computes lock-in ratios, fits, and names the cause and its parameters.

The student's rig (:func:`mystery_rig`) is the course's reference rig
(:class:`pendcon_course.refrig.ReferenceRig`, so everything it records is synthesized, not measured)
with

* a hidden effect drawn from the student's id (:func:`variant`): one of ``resonance``, ``delay``,
  ``actuator_lag``, ``gain``, ``friction``, ``none``, its parameters uniform in the ranges of
  :data:`RANGES` (ranges the Sect. II protocol can see; a gain or a friction scale within 12 % / 40 %
  of 1 is not drawn: the Sect. II data could not tell it from ``none``);
* its own small parameter deviations (:data:`DEVIATION_SPREAD`) and its own encoder jitter.

Graders:

* :func:`check_ratio_table` calls the student's ``ratio_table(records)`` (the complex ratio measured /
  simulated at each sine's frequency, from their own lock-in) on *fresh* sine records of a rig whose
  effect the grader chose, and compares with the known E(j omega) of that effect;
* :func:`check_detective` judges ``answer = {"cause": ..., "parameters": {...}}`` against the truth,
  within :data:`TOLERANCE`, which is derived from what the data determine: three times the RMS
  relative error (bias from the rig's deviations included) of the course's own diagnosis,
  :func:`pendcon_course.identification.diagnose`, on the course's Sect. II protocol over drawn
  variants and noise (:func:`tolerance_study` reproduces the numbers; the study's result is in
  :data:`TOLERANCE`'s docstring).

**Is the answer hidden?** Only with a class secret. Without one (self-study) the variant is drawn from
the student's id alone, and anyone can call :func:`variant` and read the truth: the exercise then relies
on the student's honesty. In a class the instructor sets a secret (``$PENDCON_CLASS_SECRET`` or
``$PENDCON_CLASS_SECRET_FILE``, :mod:`.variant`) in their own and the autograder's environment only,
and the hidden effect is drawn from an HMAC of the id under it (:func:`.variant.keyed_rng`). The
students' machines cannot simulate a rig they do not know, so the instructor records the data for them:
:func:`write_cases` (``python -m pendcon_course.exercises.classroom detective-cases``) records
:data:`CATALOGUE` on each student's rig into ``detective_cases/<id>/``, and :func:`mystery_rig` then
serves those recordings (:class:`RecordedRig`) instead of simulating. There, without the secret,
:func:`check_detective` checks the answer's form only and says that the instructor grades it; the
autograde (secret set) judges it against the truth.
"""
from __future__ import annotations

import os
from functools import lru_cache

import numpy as np

from .. import dataio
from ..dataio import Record
from ..identification.comparison import simulate_record
from ..parameters import NOMINAL
from ..plant import Plant
from ..refrig import Effect, ReferenceRig
from .checks import Feedback, call
from .variant import class_secret, keyed_rng, student_id

__all__ = ["EXERCISE", "CAUSES", "RANGES", "TOLERANCE", "DEVIATION_SPREAD", "variant", "mystery_rig",
           "MysteryRig", "RecordedRig", "CATALOGUE", "CASES_ENV", "cases_folder", "write_cases", "nominal_response", "effect_response", "check_ratio_table", "check_detective",
           "study_ids", "tolerance_study"]

EXERCISE = "ex02_detective"
CAUSES = ("resonance", "delay", "actuator_lag", "gain", "friction", "none")
"""The causes a variant is drawn from, with equal probability."""

RANGES = {
    "resonance": {"omega": (1500.0, 4000.0), "damping": (0.02, 0.1), "k": (30.0, 300.0)},
    "delay": {"tau": (0.005, 0.030)},
    "actuator_lag": {"T": (0.005, 0.030)},
    "gain": {"factor": ((0.70, 0.88), (1.12, 1.30))},
    "friction": {"scale": ((0.5, 0.6), (1.4, 3.0))},
}
"""Parameter ranges [SI], uniform: one interval, or two (one of them chosen with probability proportional
to its length). Fixed here, not the diagnosis tests' wider draws (resonances up to 20000 rad/s and
dampings up to 0.5, which the Sect. II protocol cannot always see): a detective's case must be
solvable from the protocol, and the tolerances below were derived on these ranges. ``friction`` draws a ``scale`` of the nominal joint-1 friction (r_c, r_v)."""

DEVIATION_SPREAD = {"m2": 0.01, "l2": 0.005, "J1S": 0.02, "r_psi_c": 0.10, "r_psi_v": 0.10}
"""Each rig's parameters deviate from nominal by a factor uniform in 1 +- these (the size of the
course rig's :data:`~pendcon_course.refrig.DEFAULT_DEVIATIONS`)."""

TOLERANCE = {
    ("resonance", "omega"): 0.02, ("resonance", "damping"): 0.2, ("resonance", "k"): 0.06,
    ("delay", "tau"): 0.2, ("actuator_lag", "T"): 0.3, ("gain", "factor"): 0.02,
    ("friction", "r_c"): 0.5, ("friction", "r_v"): None,
}
"""Relative tolerance per (cause, parameter), derived from what the data determine, estimated by two
methods over drawn rigs of the course rig (each rig with its drawn effect, deviations and noise):

* the course's own diagnosis on the Sect. II protocol (:func:`tolerance_study` on ``study_ids(6)``:
  6 rigs per input cause, 30 diagnoses, every cause named right);
* the exercise's own method (the solution notebook: lock-in ratios fitted by E(j omega), friction
  and gain fitted to the long step) on 6 rigs per cause (the first six ids ``acc<i>`` of each cause,
  30 verdicts, every cause named right).

For each method, with ``rms`` the RMS relative error against the truth (the bias from the rig's
parameter deviations included) over its n draws and ``sigma95 = rms sqrt(n / chi2_0.05(n))`` the 95 %
upper confidence bound of the error's spread, the tolerance is ``3 sigma95`` of the worse method,
rounded up to one significant digit (both studies re-run when the course rig changed to the Sect. III
search's rig):

========================= ===================== ===================== =========
parameter                 course: rms, 3 sig95  exercise: rms, 3 sig95 tolerance
========================= ===================== ===================== =========
resonance omega           0.00017, 0.00098      0.0019, 0.011          0.02
resonance damping         0.0086, 0.049         0.023, 0.13            0.2
resonance k               0.010, 0.057          0.0052, 0.030          0.06
delay tau                 0.023, 0.13           0.0027, 0.015          0.2
actuator_lag T            0.023, 0.13           0.041, 0.24            0.3
gain factor               0.0031, 0.018         0.0028, 0.016          0.02
friction r_c              0.028, 0.16           0.072, 0.41            0.5
friction r_v              0.39, 2.3             0.56, 3.2              not judged
========================= ===================== ===================== =========

``None``: the data do not determine the parameter (the course's diagnosis missed r_v by up to +84 %,
the exercise's method by up to +100 %, on six rigs each), so it is not judged. The course's
output-error fit pins a resonance down better than the lock-in method, the lock-in method a delay
(largest errors 0.04 % against 0.3 % on omega, 3.5 % against 0.4 % on tau); the exercise's step fit
of the friction misses r_c by up to 16 %, the course's by up to 6 %."""

MAX_SAMPLES = 400_000
"""Largest record the mystery rig makes (a longer one would only make the grader and the student
wait; 0.2 s at 0.5 us, or 400 s at 1 ms)."""


def _uniform(rng, spec):
    if isinstance(spec[0], tuple):
        lengths = np.array([b - a for a, b in spec])
        spec = spec[int(rng.choice(len(spec), p=lengths / lengths.sum()))]
    return float(rng.uniform(*spec))


def variant(student: str | None = None):
    """``(effect, deviations, seed)`` of a student's mystery rig (the truth the grader knows): drawn
    from the id under the class secret when one is set (:func:`.variant.keyed_rng`), else from the id
    alone (self-study: then not hidden)."""
    rng = keyed_rng(student, EXERCISE)
    cause = CAUSES[int(rng.integers(len(CAUSES)))]
    pars = {k: _uniform(rng, r) for k, r in RANGES.get(cause, {}).items()}
    if cause == "friction":
        s = pars.pop("scale")
        pars = {"r_c": NOMINAL.r_phi_c * s, "r_v": NOMINAL.r_phi_v * s}
    deviations = {k: float(1.0 + rng.uniform(-s, s)) for k, s in DEVIATION_SPREAD.items()}
    return Effect(cause, pars), deviations, int(rng.integers(2 ** 31))


class MysteryRig:
    """The student's rig: ``step``, ``sine``, ``chirp`` and ``open_loop`` as on
    :class:`~pendcon_course.refrig.ReferenceRig` (down-down by default; every call records with
    fresh encoder noise), and nothing else. The effect stays hidden (it is the exercise)."""

    __slots__ = ("step", "sine", "chirp", "open_loop", "u_max")

    def __init__(self, rig: ReferenceRig):
        u_max = rig.nominal_params.u_max

        def guard(kind, fn):
            def run(*args, sample_time, duration=None, **kw):
                if kind == "open_loop":
                    u = np.asarray(args[0] if args else kw["u"], dtype=float)
                    amp = float(np.max(np.abs(u))) if u.size else 0.0
                else:
                    amp = kw.get("amplitude", args[0] if args else None)
                if amp is not None and abs(amp) > u_max:
                    raise ValueError(f"{kind}: amplitude {amp} V is beyond the amplifier limit "
                                     f"+-{u_max} V")
                n = (np.size(args[0] if args else kw["u"]) if kind == "open_loop"
                     else int(round(duration / sample_time)))
                if n > MAX_SAMPLES or n < 1:
                    raise ValueError(f"{kind}: {n} samples; the rig records 1..{MAX_SAMPLES}")
                if duration is None:
                    return fn(*args, sample_time=sample_time, **kw)
                return fn(*args, sample_time=sample_time, duration=duration, **kw)
            run.__doc__ = fn.__doc__
            run.__name__ = kind
            return run

        self.step = guard("step", rig.step)
        self.sine = guard("sine", rig.sine)
        self.chirp = guard("chirp", rig.chirp)
        self.open_loop = guard("open_loop", rig.open_loop)
        self.u_max = u_max

    def __repr__(self):
        return "MysteryRig(step, sine, chirp, open_loop; the effect is hidden)"


CATALOGUE = (
    [("step", {"amplitude": 2.0, "sample_time": 1e-3, "duration": 3.0, "t_step": 0.1}),
     ("step", {"amplitude": 4.0, "sample_time": 1e-3, "duration": 3.0, "t_step": 0.1})]
    + [("sine", {"amplitude": 2.0 if w < 100 else 5.0, "frequency": w, "sample_time": 1e-3 if w < 200 else 2e-4,
                 "duration": max(1.0, 30 * 2 * np.pi / w) if w < 200 else 0.4})
       for w in (15.0, 30.0, 60.0, 120.0, 250.0, 500.0)]
    + [("sine", {"amplitude": 5.0, "frequency": float(w), "sample_time": 5e-5, "duration": 0.1})
       for w in np.arange(1000.0, 5001.0, 250.0)]
    + [("chirp", {"amplitude": 5.0, "w0": 500.0, "w1": 6000.0, "sample_time": 2e-5, "duration": 0.2})])
"""The experiments an instructor records on each student's rig in a class (:func:`write_cases`):
``(kind, keyword arguments)`` of :class:`~pendcon_course.refrig.ReferenceRig`'s methods (SI: V, rad/s,
s). Two long steps, sines from 15 to 500 rad/s and from 1000 to 5000 rad/s every 250 rad/s, a fast
chirp: what the Sect. II protocol and the solution use."""
CASES_ENV = "PENDCON_DETECTIVE_CASES"
"""Environment variable naming the folder of the instructor's recordings (default ``detective_cases``
in the working folder, beside the notebook)."""


def cases_folder(student: str | None = None):
    """The folder of the student's recorded case (``<cases>/<id>``) if there is one, else None."""
    root = os.environ.get(CASES_ENV, "").strip() or "detective_cases"
    path = os.path.join(root, student_id(student))
    return path if os.path.isdir(path) else None


def _recorded(rig: ReferenceRig):
    """The :data:`CATALOGUE` recorded on ``rig``, in order (fresh noise in each record)."""
    out = []
    for kind, kw in CATALOGUE:
        rec = getattr(rig, kind)(**kw)
        rec.meta["description"] = ("synthesized by the course's reference rig (pendcon_course.refrig) for "
                                   "the detective exercise; not a real measurement")
        out.append(rec)
    return out


def write_cases(students, folder) -> list:
    """Record :data:`CATALOGUE` on each student's mystery rig into ``folder/<id>/NN_kind.csv`` (course
    data files) and return the folders written. Needs the class secret (else the data would come from
    the public variant, whose truth any student can compute): a ValueError without it."""
    if class_secret() is None:
        raise ValueError("no class secret: set PENDCON_CLASS_SECRET (or PENDCON_CLASS_SECRET_FILE) before "
                         "recording cases; without it the hidden effect follows from the id alone")
    written = []
    for sid in students:
        sid = student_id(sid)
        effect, deviations, seed = variant(sid)
        path = os.path.join(folder, sid)
        os.makedirs(path, exist_ok=True)
        for i, ((kind, _), rec) in enumerate(zip(CATALOGUE, _recorded(
                ReferenceRig(seed=seed, effect=effect, deviations=deviations)))):
            dataio.save(os.path.join(path, f"{i:02d}_{kind}.csv"), rec)
        written.append(path)
    return written


class RecordedRig:
    """A student's rig in a class: the instructor's recordings of :data:`CATALOGUE` on it
    (:func:`write_cases`), served by the same calls as :class:`MysteryRig` (``rig.step(...)``,
    ``rig.sine(...)``, ``rig.chirp(...)`` with the catalogue's arguments). ``catalogue`` lists what was
    recorded; ``records()`` returns all of it. A call with other arguments says what there is (a step's
    ``t_step`` is not matched: every recorded step starts at 0.1 s)."""

    __slots__ = ("_recs", "catalogue", "u_max")

    def __init__(self, folder: str):
        files = sorted(f for f in os.listdir(folder) if f.endswith(".csv"))
        if not files:
            raise ValueError(f"{folder}: no recordings (.csv) in the case folder")
        self._recs = [dataio.load(os.path.join(folder, f)) for f in files]
        keys = ("amplitude", "frequency", "w0", "w1", "sample_time")
        self.catalogue = [(r.experiment, {k: float(r.meta[k]) for k in keys if k in r.meta}
                           | {"duration": round(len(r) * r.sample_time, 6)}) for r in self._recs]
        self.u_max = 10.0

    def records(self):
        """Every recording of the case (a list of ``dataio.Record``)."""
        return list(self._recs)

    def _find(self, kind, kw):
        for rec, (k, have) in zip(self._recs, self.catalogue):
            same = all(np.isclose(float(kw[n]), float(v), rtol=1e-6) for n, v in have.items()
                       if n in kw and n != "duration")
            if k == kind and same and int(round(float(kw["duration"]) / float(kw["sample_time"]))) == len(rec):
                return rec
        listed = "; ".join(f"{k} {have}" for k, have in self.catalogue if k == kind) or "none"
        raise ValueError(f"your instructor recorded no {kind} with {kw} on your rig (in a class the rig is "
                         f"a set of recordings; rig.catalogue lists them). Recorded {kind}s: {listed}")

    def step(self, amplitude, sample_time, duration, **kw):
        return self._find("step", dict(amplitude=amplitude, sample_time=sample_time, duration=duration))

    def sine(self, amplitude, frequency, sample_time, duration, **kw):
        return self._find("sine", dict(amplitude=amplitude, frequency=frequency, sample_time=sample_time,
                                       duration=duration))

    def chirp(self, amplitude, w0, w1, sample_time, duration, **kw):
        return self._find("chirp", dict(amplitude=amplitude, w0=w0, w1=w1, sample_time=sample_time,
                                        duration=duration))

    def __repr__(self):
        return f"RecordedRig({len(self._recs)} recordings of your rig by your instructor; the effect is hidden)"


def mystery_rig(student: str | None = None):
    """The student's rig, the same for the same id: the instructor's recordings when a case folder
    for the id exists (:func:`cases_folder`: a :class:`RecordedRig`), else simulated
    (:class:`MysteryRig`; with the class secret set, the secret's variant, as the autograde sees it)."""
    folder = cases_folder(student)
    if folder is not None:
        return RecordedRig(folder)
    effect, deviations, seed = variant(student)
    return MysteryRig(ReferenceRig(seed=seed, effect=effect, deviations=deviations))


def nominal_response(record: Record) -> np.ndarray:
    """The nominal model's (phi, delta) [rad] for the record's input, from rest (an (N, 2) array)."""
    return simulate_record(Plant.nominal(), record)


def effect_response(cause: str, parameters: dict, omega) -> np.ndarray:
    """E(j omega) of an input effect (1 for friction and none) [-]: what measured / simulated is."""
    from ..identification.candidates import extension_response
    return extension_response(cause, parameters, omega)


# --- the ratio table, checked on fresh data ---------------------------------------------------------

_CHECK_RIGS = (Effect("actuator_lag", {"T": 0.008}), Effect("gain", {"factor": 0.8}),
               Effect("delay", {"tau": 0.012}))
# the lag first: for |E| = 1 (a delay) an inverted ratio and a conjugated one look the same
_CHECK_OMEGAS = (40.0, 120.0, 300.0)
REL_TOL_RATIO = 0.05
"""A ratio is right within 5 % of |E| plus four lock-in standard deviations (a rig without parameter
deviations, so E(j omega) is the truth up to noise and the small-swing nonlinearity)."""


@lru_cache(maxsize=4)
def _fresh_sines(seed: int):
    """Sine records at three frequencies from each check rig, and the lock-in std of their ratio
    (cached: the same seed makes the same records)."""
    rng = np.random.default_rng(seed)
    out = []
    for eff in _CHECK_RIGS:
        rig = ReferenceRig(seed=int(rng.integers(2 ** 31)), effect=eff, deviations={})
        for w in _CHECK_OMEGAS:
            amp = 2.0 if w < 100 else 5.0
            rec = rig.sine(amplitude=amp, frequency=w, sample_time=1e-3 if w < 200 else 2e-4,
                           duration=max(1.0, 30 * 2 * np.pi / w) if w < 200 else 0.4)
            out.append((eff, w, rec, _course_ratio(rec)[1]))
    return tuple(out)


def _course_ratio(rec):
    """The course's pooled lock-in ratio of a record after its first 30 % (start-up) and its std."""
    from ..identification.frequency import lockin_ratio
    from ..identification.comparison import measured
    a = int(0.3 * len(rec))
    ys = nominal_response(rec)
    pt = lockin_ratio(rec.t[a:], measured(rec)[a:], ys[a:], rec.meta["frequency"])
    return pt.ratio, 1.0 / np.sqrt(max(pt.weight, 1e-300))


def check_ratio_table(func, seed: int = 0) -> Feedback:
    """``func(records) -> {omega [rad/s]: complex measured / simulated}`` for sine records, checked
    on fresh sines of three rigs with known effects (a delay, a lag, a gain) against E(j omega)."""
    fb = Feedback("ratio table (lock-in, measured / simulated)")
    data = _fresh_sines(seed)
    for eff in _CHECK_RIGS:
        recs = [r for e, _, r, _ in data if e is eff]
        sds = [sd for e, _, _, sd in data if e is eff]
        table, err = call(fb, func, recs)
        if err is not None:
            return fb
        if not isinstance(table, dict) or len(table) != len(recs):
            return fb.fail(f"return a dict {{omega: ratio}} with one entry per sine record "
                           f"({len(recs)} here); got {type(table).__name__}"
                           + (f" of {len(table)}" if hasattr(table, "__len__") else ""))
        for w, rec, sd in zip(_CHECK_OMEGAS, recs, sds):
            key = next((k for k in table if np.isclose(float(k), w, rtol=1e-6)), None)
            if key is None:
                keys = sorted(float(k) for k in table)
                if any(np.isclose(k, w / (2 * np.pi), rtol=1e-3) for k in keys):
                    return fb.fail("key the table by omega in rad/s (record.meta['frequency']), not "
                                   "by the frequency in Hz")
                return fb.fail(f"no entry for the sine at {w:g} rad/s (keys {keys})")
            try:
                R = complex(table[key])
            except (TypeError, ValueError):
                return fb.fail(f"the ratio at {w:g} rad/s must be one complex number (amplitude and "
                               f"phase), got {table[key]!r}")
            E = complex(effect_response(eff.cause, eff.parameters, np.array([w]))[0])
            tol = REL_TOL_RATIO * abs(E) + 4 * sd
            if abs(R - E) <= tol:
                continue
            if abs(1 / R - E) <= tol if R != 0 else False:
                return fb.fail("your ratio is simulated / measured: the table wants measured / "
                               "simulated (what the model misses, E(j omega))")
            if abs(np.conj(R) - E) <= tol:
                return fb.fail("the phase has the wrong sign: with y = Re(A exp(j omega t)) a delay or "
                               "a lag makes the measured phase *lag* (angle of the ratio < 0). Check "
                               "the sign of your sine column (-sin, not +sin) or use the conjugate")
            if abs(abs(R) - abs(E)) <= tol and abs(np.angle(R / E)) > 0.2:
                return fb.fail(f"the amplitude at {w:g} rad/s is right but the phase is off by "
                               f"{np.degrees(np.angle(R / E)):+.0f} deg: fit cos and sin at the *same* "
                               "times for measured and simulated (the same time base)")
            if abs(R) < 0.2 * abs(E):
                return fb.fail(f"the ratio at {w:g} rad/s is almost 0: is the lock-in frequency in "
                               "rad/s (exp(j omega t) with omega = record.meta['frequency'])?")
            return fb.fail(f"at {w:g} rad/s on a rig with a known {eff.cause} your ratio is "
                           f"{abs(R):.3f} at {np.degrees(np.angle(R)):+.1f} deg, the effect's is "
                           f"{abs(E):.3f} at {np.degrees(np.angle(E)):+.1f} deg. A slow swing of the "
                           "pendulum from the sine's start-up leaks into a plain cos/sin fit: skip the "
                           "start (say the first 30 %) and fit an offset and a slow drift (low-order "
                           "polynomial) together with cos and sin")
    fb.note(f"matches E(j omega) of a known lag, gain and delay on fresh sines at "
            f"{', '.join(f'{w:g}' for w in _CHECK_OMEGAS)} rad/s")
    return fb


# --- the verdict -------------------------------------------------------------------------------------

_HINT = {
    ("delay", "actuator_lag"): "a lag lowers |ratio| as the frequency rises; a delay keeps |ratio| = 1 and "
                               "only turns the phase (linearly in omega)",
    ("resonance", None): "look above 1000 rad/s: a resonance at the input raises the ratio by tens of dB "
                         "near its frequency (sample fast: the step and sines of Sect. II at 20-50 us)",
    ("gain", None): "at low frequency (below the pendulum's own dynamics, or a step) the ratio is a "
                    "constant; is it 1?",
    ("friction", None): "friction shows where the motion is slow and large (the long step, a free swing): "
                        "fit r_c and r_v to a long step; input effects leave the ratio of a small fast "
                        "sine unchanged",
    ("none", None): "before you name an effect, compare its fit with the nominal model's: does it "
                    "improve the fit by more than the noise (and the rig's small parameter deviations) "
                    "would?",
}


_UNIT_SLIPS = ((1e3, "looks like it is in ms instead of s"),
               (2 * np.pi, "is 2 pi too large: the parameters are angular frequencies in rad/s"),
               (1 / (2 * np.pi), "looks like it is in Hz instead of rad/s"))


def _units_hint(cause, name, got, true):
    """A hint when ``got`` is ``true`` times a typical unit slip (ms, 2 pi), else None."""
    r = got / true if true else np.inf
    for factor, text in _UNIT_SLIPS:
        if np.isclose(r, factor, rtol=0.1):
            return f"{name} {text}"
    if cause == "resonance" and name == "k" and np.isclose(got, true + 1, rtol=0.05):
        return "k is the k_I of eq. (2.3): the numerator's s^2 coefficient is 1 + k"
    return None


def check_detective(student: str | None, answer) -> Feedback:
    """Judge ``answer = {"cause": ..., "parameters": {...}}`` (or a function without arguments
    returning it) for the student's mystery rig.

    The cause must be the hidden one; each parameter must lie within :data:`TOLERANCE` (relative) of
    the truth (a parameter whose tolerance is None only has to be a positive number). Parameters in
    SI units, named as the CONTRACT's diagnosis names them (resonance:
    omega [rad/s], damping, k; delay: tau [s]; actuator_lag: T [s]; gain: factor; friction: r_c
    [N m], r_v [N m s/rad]; none: {}).
    """
    fb = Feedback("the detective")
    effect, _, _ = variant(student)
    if callable(answer):                  # a function that makes the answer (so a stub fails here)
        answer, err = call(fb, answer)
        if err is not None:
            return fb
    if not isinstance(answer, dict) or "cause" not in answer:
        return fb.fail('answer must be a dict {"cause": ..., "parameters": {...}}')
    cause = answer["cause"]
    pars = answer.get("parameters") or {}
    if cause not in CAUSES:
        return fb.fail(f"cause {cause!r} is not one of {', '.join(CAUSES)}")
    if not isinstance(pars, dict):
        return fb.fail("parameters must be a dict {name: value}")
    if class_secret() is None and cases_folder(student) is not None:
        # a class: the truth is not on this machine (the instructor's recordings came without it)
        fb.name = "the detective (form checked here; your instructor's autograde judges it)"
        return fb.note(f"your answer {cause!r} with {pars or 'no parameters'} is well formed; whether it is "
                       "what your rig hides is decided when your instructor grades (the truth is not on "
                       "your machine)")
    if cause != effect.cause:
        hint = _HINT.get((cause, effect.cause)) or _HINT.get((effect.cause, cause)) \
            or _HINT.get((effect.cause, None))
        return fb.fail(f"{cause!r} is not what this rig hides. {hint}")
    if cause == "none":
        return fb.note("no effect: right, the differences are the rig's small parameter deviations "
                       "and the encoder noise")
    want = set(effect.parameters)
    if set(pars) != want:
        return fb.fail(f"a {cause} has the parameters {', '.join(sorted(want))}; got "
                       f"{', '.join(sorted(pars)) or 'none'}")
    for name in sorted(want):
        true, tol = effect.parameters[name], TOLERANCE[(cause, name)]
        try:
            got = float(pars[name])
        except (TypeError, ValueError):
            return fb.fail(f"{name} must be a number, got {pars[name]!r}")
        if tol is None:
            if not (np.isfinite(got) and got > 0):
                fb.fail(f"{name} must be a positive number")
            continue
        if abs(got - true) <= tol * abs(true):
            continue
        hint = _units_hint(cause, name, got, true)
        fb.fail(f"{name} = {got:.4g} is further than {100 * tol:.0f} % from what this rig's data "
                "determine" + (f": {hint}" if hint else
                               (": too large" if got > true else ": too small")
                               + "; sharpen the experiment where the effect shows most"))
    if fb.passed:
        judged = [n for n in sorted(want) if TOLERANCE[(cause, n)] is not None]
        fb.note("the cause is right and every parameter within what the data determine ("
                + ", ".join(f"{n} {100 * TOLERANCE[(cause, n)]:.2g} %" for n in judged) + ")"
                + "".join(f"; {n} is not judged: the course's own diagnosis cannot pin it down on such "
                          "data" for n in sorted(want) if n not in judged))
    return fb


# --- where TOLERANCE comes from ----------------------------------------------------------------------

def study_ids(n_per_cause: int = 6, causes=CAUSES[:-1]):
    """Ids ``"study-<i>"`` whose variants give ``n_per_cause`` of each cause, round-robin over the
    causes (so that a study cut short still covers all of them)."""
    found = {c: [] for c in causes}
    i = 0
    while any(len(v) < n_per_cause for v in found.values()):
        sid = f"study-{i}"
        i += 1
        c = variant(sid)[0].cause
        if c in found and len(found[c]) < n_per_cause:
            found[c].append(sid)
    return [found[c][k] for k in range(n_per_cause) for c in causes]


def tolerance_study(ids, out=None):
    """Relative errors of the course's diagnosis on the Sect. II protocol for the variants ``ids``.

    Each rig records :data:`~pendcon_course.refrig.SECTION_II_PLAN` and
    :func:`~pendcon_course.identification.diagnose` diagnoses it. Returns ``{(cause, name): [relative
    error, ...]}`` and the list of wrong causes; ``out`` (a callable) gets one line per variant.
    ``3 * RMS`` of each list, rounded up, is :data:`TOLERANCE` (slow: 5-10 s per variant).
    """
    from ..identification import diagnose
    from ..refrig import section_ii_experiments
    errors, wrong = {}, []
    for sid in ids:
        eff, dev, seed = variant(sid)
        recs = list(section_ii_experiments(ReferenceRig(seed=seed, effect=eff, deviations=dev)).values())
        d = diagnose(recs)
        if d.cause != eff.cause:
            wrong.append((sid, eff, d.cause))
        else:
            for name, true in eff.parameters.items():
                errors.setdefault((eff.cause, name), []).append((d.parameters[name] - true) / true)
        if out is not None:
            out(f"{sid} {eff.cause} {eff.parameters} -> {d.cause} {d.parameters}")
    return errors, wrong
