"""The issue's central chain on randomly drawn rigs: foreign logs -> ``import`` -> ``calibrate`` ->
the profile it writes -> ``diagnose`` of the Sect. II protocol recorded on the same rig.

Each draw is a rig drawn around the course's (:func:`tests.calibration_helpers.make_draw`: masses and
lengths +-30 %, inertias, friction x0.3-3 on both joints, rotors behind gears, encoder offsets of a
few counts), four foreign logs from it (other column names, a flipped sign, jittered time stamps, a
second torque column, every record starting in motion) turned into the course's format by
``import``, calibrated from the course's profile as START. The protocol is then recorded on the
reference rig built on the same truth, without the reference rig's documented deviations (the truth
*is* the drawn rig), with an effect drawn from the registry seeded by (cause, seed), or none.

Required: with nothing hidden, ``none`` against the calibrated profile; with an effect, that cause
against the calibrated profile (or ``none`` where the truth's own simulation shows that the
protocol cannot see it), its parameters inside their 95 % intervals (their coverage over many
draws is checked in ``tests/test_diagnosis_intervals.py``), and ``parameters`` against START (the
course's rig: the mechanics before calibration), whatever is hidden. The rigs are voltage rigs: the protocol's
amplitudes are volts. Everything here is synthesized by the course's reference rig
(``pendcon_course/refrig.py``), not measured.
"""
import pytest

from pendcon_course import rigs
from pendcon_course.calibration import calibrate
from pendcon_course.calibration.command import fitted_parameters, profile_notes
from pendcon_course.calibration.foreign import rig_parameters
from pendcon_course.causes import get
from pendcon_course.identification import diagnose
from pendcon_course.identification import selection as sel
from pendcon_course.refrig import Effect, ReferenceRig, cause_rng, draw_effect
from tests.calibration_helpers import make_draw
from tests.identification_helpers import record
from tests.test_diagnosis_hidden import SHORT, visible

_CACHE = {}


def calibrated(tmp_path_factory, seed):
    """(truth, START, the calibrated profile's parameters as read back from the file) of draw ``seed``."""
    if seed not in _CACHE:
        tmp = tmp_path_factory.mktemp(f"chain{seed}")
        d = make_draw("chain", seed, tmp, kind="voltage", n_logs=4, duration=5.0)
        cal = calibrate(d.records, d.start)
        start = rig_parameters(d.start)
        path = tmp / "fitted.toml"
        rigs.save(path, fitted_parameters(cal, start), "drawn rig (calibrated)", profile_notes(cal))
        _CACHE[seed] = (rig_parameters(d.truth), start, rigs.load(path).parameters, cal)
    return _CACHE[seed]


def protocol(tmp_path, truth, effect, seed):
    """The shortened Sect. II protocol recorded on the drawn rig itself, hiding ``effect``."""
    return record(tmp_path, ReferenceRig(seed=500 + seed, effect=effect, params=truth, deviations={}), SHORT)


def check_chain(tmp_path, tmp_path_factory, cause, seed):
    truth, start, fitted, cal = calibrated(tmp_path_factory, seed)
    # the profile carries the model error calibrate measured, and the diagnosis judges against it
    assert fitted.model_error == pytest.approx(cal.model_error, rel=1e-12)
    assert 0.0 <= fitted.model_error < 0.1
    effect = Effect("none") if cause == "none" else draw_effect(cause, cause_rng(cause, seed), truth)
    recs = protocol(tmp_path, truth, effect, seed)
    d = diagnose(recs, params=fitted)
    assert d.tolerance == fitted.model_error
    if cause == "none":
        assert d.cause == "none", d.evidence
    elif d.cause == "none":      # only where the protocol cannot see the effect (the truth's own
        # noise-free simulation changes by less than the floor: a resonance far above 6000 rad/s)
        assert visible(recs, truth, effect, fitted.model_error) < sel.NONE_MISFIT, (effect, d.evidence)
    else:
        assert cause in {d.cause, *d.ties}, f"{effect}: {d.cause} (ties {d.ties}): {d.evidence}"
        if d.cause == cause:
            assert set(d.intervals) == set(get(cause).names)
            for name, true in effect.parameters.items():
                lo, hi = d.intervals[name]
                assert lo <= true <= hi, (name, true, d.intervals, d.evidence)
    before = diagnose(recs, params=start)
    assert before.cause == "parameters", before.evidence
    assert "calibrate" in before.evidence
    return d, before


@pytest.mark.slow          # a calibration and two diagnoses: some 25-40 s
def test_calibrate_then_diagnose_a_hidden_resonance(tmp_path, tmp_path_factory):
    check_chain(tmp_path, tmp_path_factory, "resonance", 1)


@pytest.mark.slow          # the same two calibrations (cached), two diagnoses each
@pytest.mark.parametrize("cause,seed", [("none", 1), ("delay", 1), ("gain", 2), ("resonance", 2)])
def test_calibrate_then_diagnose_more_draws(tmp_path, tmp_path_factory, cause, seed):
    check_chain(tmp_path, tmp_path_factory, cause, seed)
