"""The one loader (pendcon_course.dataio), case by case: every unusable file is refused with a
one-line DataError naming the file, the line where known, and the problem; a good file round-trips."""
import numpy as np
import pytest

from pendcon_course import DataError
from pendcon_course.dataio import Record, load, save

HEAD = ("# pendcon-data: 1\n# experiment: step\n# equilibrium: down-down\n# sample_time: 0.001\n"
        "# amplitude: 1.0\n")
GOOD_ROWS = "t,u,phi,delta\n0,1,0,0\n0.001,1,0.0001,0\n0.002,1,0.0002,-0.0001\n"


def _write(tmp_path, text, name="x.csv", mode="w"):
    p = tmp_path / name
    if mode == "wb":
        p.write_bytes(text)
    else:
        p.write_text(text)
    return p


def _refused(path, *words, line=None):
    with pytest.raises(DataError) as exc:
        load(path)
    msg = str(exc.value)
    assert "\n" not in msg
    assert msg.startswith(str(path) + (f":{line}:" if line is not None else ":")), msg
    for w in words:
        assert w in msg, msg
    return msg


def test_good_file_loads(tmp_path):
    rec = load(_write(tmp_path, HEAD + "# operator: someone\n" + GOOD_ROWS))
    assert rec.experiment == "step" and rec.equilibrium == "down-down"
    assert rec.sample_time == 0.001 and rec.meta["amplitude"] == 1.0
    assert rec.meta["operator"] == "someone"         # unknown keys are kept
    np.testing.assert_allclose(rec.phi, [0, 1e-4, 2e-4])
    assert len(rec) == 3


def test_round_trip(tmp_path):
    n = 50
    rec = Record({"experiment": "sine", "equilibrium": "down-down", "sample_time": 5e-5,
                  "amplitude": 5.0, "frequency": 2470.0},
                 {"t": np.arange(n) * 5e-5, "u": 5 * np.sin(2470 * np.arange(n) * 5e-5),
                  "phi": np.round(np.random.default_rng(0).normal(size=n), 4), "delta": np.zeros(n)})
    p = tmp_path / "r.csv"
    save(p, rec)
    back = load(p)
    assert back.meta["frequency"] == 2470.0
    for c in ("t", "u", "phi", "delta"):
        np.testing.assert_allclose(back.columns[c], rec.columns[c], rtol=1e-11, atol=1e-15)


def test_empty(tmp_path):
    _refused(_write(tmp_path, ""), "empty")
    _refused(_write(tmp_path, "  \n\n", name="blank.csv"), "empty")


def test_binary(tmp_path):
    _refused(_write(tmp_path, b"\x89PNG\r\n\x1a\n\x00\x00", mode="wb"), "binary")
    _refused(_write(tmp_path, b"# pendcon-data: 1\n\xff\xfe\xfa\n", name="b2.csv", mode="wb"),
             "UTF-8", line=2)


def test_missing_metadata(tmp_path):
    _refused(_write(tmp_path, HEAD.replace("# experiment: step\n", "") + GOOD_ROWS), "experiment")
    _refused(_write(tmp_path, HEAD.replace("# sample_time: 0.001\n", "") + GOOD_ROWS, "n2.csv"),
             "sample_time")
    _refused(_write(tmp_path, HEAD.replace("# amplitude: 1.0\n", "") + GOOD_ROWS, "n3.csv"),
             "amplitude")
    _refused(_write(tmp_path, HEAD.replace("# pendcon-data: 1\n", "") + GOOD_ROWS, "n4.csv"),
             "pendcon-data")


def test_unknown_metadata_values(tmp_path):
    _refused(_write(tmp_path, HEAD.replace("step", "stpe") + GOOD_ROWS), "unknown experiment", line=2)
    _refused(_write(tmp_path, HEAD.replace("down-down", "sideways") + GOOD_ROWS, "e.csv"),
             "unknown equilibrium", line=3)
    _refused(_write(tmp_path, HEAD.replace("0.001", "fast") + GOOD_ROWS, "s.csv"), "sample_time", line=4)
    _refused(_write(tmp_path, HEAD.replace("0.001", "-0.001") + GOOD_ROWS, "s2.csv"), "positive",
             line=4)
    _refused(_write(tmp_path, HEAD.replace("pendcon-data: 1", "pendcon-data: 7") + GOOD_ROWS, "v.csv"),
             "version", line=1)
    _refused(_write(tmp_path, HEAD + "# amplitude: 2\n" + GOOD_ROWS, "d.csv"), "twice", line=6)


def test_missing_and_duplicate_columns(tmp_path):
    _refused(_write(tmp_path, HEAD + "t,u,phi\n0,1,0\n0.001,1,0\n"), "missing column", "delta", line=6)
    _refused(_write(tmp_path, HEAD + "t,u,phi,delta,phi\n0,1,0,0,0\n0.001,1,0,0,0\n", "d.csv"),
             "duplicate column 'phi'", line=6)
    _refused(_write(tmp_path, HEAD + "t,u,phi,delta,theta\n0,1,0,0,0\n0.001,1,0,0,0\n", "u.csv"),
             "unknown column 'theta'", line=6)
    _refused(_write(tmp_path, HEAD + "0,1,0,0\n0.001,1,0,0\n", "h.csv"), "header", line=6)


def test_non_numeric_and_nan(tmp_path):
    _refused(_write(tmp_path, HEAD + GOOD_ROWS + "0.003,one,0,0\n"), "non-numeric", "'u'", line=10)
    _refused(_write(tmp_path, HEAD + GOOD_ROWS + "0.003,1,nan,0\n", "n.csv"), "NaN", "'phi'", line=10)
    _refused(_write(tmp_path, HEAD + GOOD_ROWS + "0.003,1,0,inf\n", "i.csv"), "'delta'", line=10)


def test_ragged_rows(tmp_path):
    _refused(_write(tmp_path, HEAD + GOOD_ROWS + "0.003,1,0\n"), "3 values", "4 columns", line=10)
    _refused(_write(tmp_path, HEAD + GOOD_ROWS + "0.003,1,0,0,5\n", "r2.csv"), "5 values", line=10)


def test_time_not_starting_at_zero(tmp_path):
    _refused(_write(tmp_path, HEAD + "t,u,phi,delta\n0.5,1,0,0\n0.501,1,0,0\n"), "start at 0", line=7)


def test_non_uniform_time(tmp_path):
    _refused(_write(tmp_path, HEAD + "t,u,phi,delta\n0,1,0,0\n0.001,1,0,0\n0.0025,1,0,0\n"
                    "0.0035,1,0,0\n"), "not uniform", line=9)


def test_sample_time_disagrees_with_t(tmp_path):
    _refused(_write(tmp_path, HEAD + "t,u,phi,delta\n0,1,0,0\n0.002,1,0,0\n0.004,1,0,0\n"),
             "disagrees", line=8)


def test_jitter_within_contract_is_accepted(tmp_path):
    rows = "t,u,phi,delta\n0,1,0,0\n0.0010000000005,1,0,0\n0.002,1,0,0\n"  # 5e-7 relative
    assert len(load(_write(tmp_path, HEAD + rows))) == 3


def test_metadata_after_header_and_too_few_rows(tmp_path):
    _refused(_write(tmp_path, HEAD + "t,u,phi,delta\n0,1,0,0\n# note: late\n0.001,1,0,0\n"),
             "metadata line after the header", line=8)
    _refused(_write(tmp_path, HEAD + "t,u,phi,delta\n0,1,0,0\n", "one.csv"), "at least 2",
             "complete: false")


def test_one_row_is_enough_in_a_file_marked_incomplete(tmp_path):
    """A rig fault right after the start: the one sample taken stays loadable (nothing lost)."""
    head = HEAD + "# complete: false\n# fault: e-stop by the host\n"
    rec = load(_write(tmp_path, head + "t,u,phi,delta\n0,1,0,0\n", "one.csv"))
    assert len(rec) == 1 and rec.meta["complete"] == "false"
    _refused(_write(tmp_path, head + "t,u,phi,delta\n", "none.csv"), "at least 1")
    _refused(_write(tmp_path, head + "t,u,phi,delta\n0.5,1,0,0\n", "late.csv"), "start at 0")


def test_missing_file(tmp_path):
    _refused(tmp_path / "nope.csv", "no such file")


def test_u2_column_and_start_key(tmp_path):
    text = ("# pendcon-data: 1\n# experiment: free\n# equilibrium: down-down\n# sample_time: 0.001\n"
            "# start: measured\nt,u,phi,delta,u2\n0,0,0.3,0,0.01\n0.001,0,0.31,0,-0.02\n")
    rec = load(_write(tmp_path, text))
    assert rec.start == "measured" and rec.meta["start"] == "measured"
    np.testing.assert_array_equal(rec.u2, [0.01, -0.02])
    p = tmp_path / "back.csv"
    save(p, rec)
    back = load(p)
    assert list(back.columns) == ["t", "u", "phi", "delta", "u2"] and back.start == "measured"
    np.testing.assert_array_equal(back.u2, rec.u2)
    # without the key and the column: at rest, no torque at D2
    plain = load(_write(tmp_path, HEAD + GOOD_ROWS, name="plain.csv"))
    assert plain.start == "rest" and "start" not in plain.meta
    np.testing.assert_array_equal(plain.u2, np.zeros(3))


def test_bad_start_and_u2_are_refused(tmp_path):
    _refused(_write(tmp_path, HEAD + "# start: moving\n" + GOOD_ROWS), "unknown start 'moving'",
             "rest, measured", line=6)
    _refused(_write(tmp_path, HEAD + "# start:\n" + GOOD_ROWS, name="e.csv"), "unknown start", line=6)
    bad = HEAD + "t,u,phi,delta,u2\n0,1,0,0,0\n0.001,1,0,0,nan\n"
    _refused(_write(tmp_path, bad, name="n.csv"), "column 'u2' is nan", line=8)
    bad = HEAD + "t,u,phi,delta,u2\n0,1,0,0,0\n0.001,1,0,0,1e999\n"
    _refused(_write(tmp_path, bad, name="i.csv"), "column 'u2'", line=8)
