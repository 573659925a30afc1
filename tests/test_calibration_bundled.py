"""The bundled foreign log (data/FOREIGN.md): it regenerates bit for bit from the bundled profile
"other_lab", and calibrating it from a datasheet START recovers that profile's base parameters inside
the reported 95 % intervals, with the held-out fit at the noise floor the true profile reaches."""
import os

import pytest

from pendcon_course import rigs
from pendcon_course.calibration import base_from_named, calibrate, foreign
from pendcon_course.calibration.base import named_start
from pendcon_course.calibration.fitting import held_out_fit
from pendcon_course.logimport import import_log

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LOG = os.path.join(HERE, "data", "foreign_other_lab.csv")


def test_bundled_log_regenerates_bit_for_bit(tmp_path):
    foreign.write_bundled(tmp_path / "again.csv")
    with open(LOG, "rb") as a, open(tmp_path / "again.csv", "rb") as b:
        assert a.read() == b.read()


@pytest.fixture(scope="module")
def calibrated():
    rec = import_log(LOG, foreign.BUNDLED_MAP, sample_time=0.004, start="measured")
    truth = rigs.bundled("other_lab").parameters
    start = foreign.datasheet_start(truth)
    return rec, start, truth, calibrate([rec], start)


def test_calibration_recovers_the_other_lab_profile(calibrated):
    rec, start, truth, cal = calibrated
    tb = base_from_named(named_start(truth))
    inside = {n: cal.intervals[n][0] <= tb[n] <= cal.intervals[n][1] for n in tb if n in cal.intervals}
    assert len(inside) == 12 and all(inside.values()), inside


def test_held_out_fit_reaches_the_true_profiles(calibrated):
    rec, start, truth, cal = calibrated
    floor = held_out_fit([rec], start, base_from_named(named_start(truth)))
    for f, fit in cal.fit_after.items():
        assert fit >= floor[f] - 0.02 and fit > cal.fit_before[f] + 1.0
