"""The rig search of ``pendcon_course.facts.search``: draws reproducible from the seed, only plausible
rigs, and the profile it writes reads back to the same parameters."""
import numpy as np

from pendcon_course import rigs
from pendcon_course.facts import COURSE_TUNING
from pendcon_course.facts.search import draw_rig, draw_sect4, draw_sect5, plausible, write_profile
from pendcon_course.parameters import NOMINAL, SHORT_LINK_CANDIDATE


def test_draws_are_reproducible_from_the_seed_and_plausible():
    a = [draw_rig(np.random.default_rng(7), SHORT_LINK_CANDIDATE) for _ in range(2)]
    assert a[0] == a[1]
    rng = np.random.default_rng(3)
    rigs = [draw_rig(rng, NOMINAL, spread=2.0) for _ in range(50)]
    assert all(plausible(p) for p in rigs)
    assert all(0.1 <= p.c_a <= 0.5 for p in rigs)
    assert len({p.m1 for p in rigs}) == 50
    t1 = draw_sect4(np.random.default_rng(5), COURSE_TUNING)
    t2 = draw_sect4(np.random.default_rng(5), COURSE_TUNING)
    assert t1 == t2 and 50 <= t1.hinf.w_N <= 150 and t1.mu.k1 >= t1.hinf.k1
    t5 = draw_sect5(np.random.default_rng(5), COURSE_TUNING, NOMINAL)
    ws = dict(t5.notch)["w_s"]
    assert 0.9 * (NOMINAL.c / NOMINAL.m0) ** 0.5 <= ws <= 1.1 * (NOMINAL.c / NOMINAL.m0) ** 0.5


def test_implausible_rigs_are_refused():
    assert not plausible(NOMINAL.with_(l1=0.3))                      # S1 beyond D2
    assert not plausible(NOMINAL.with_(J2S=0.1 * NOMINAL.m2 * (2 * NOMINAL.l2) ** 2 / 12))


def test_written_profile_reads_back(tmp_path):
    p = draw_rig(np.random.default_rng(11), NOMINAL)
    path = tmp_path / "cand.toml"
    write_profile(str(path), p, "candidate 11", notes="test")
    text = path.read_text()
    assert text.startswith("# test\npendcon-rig = 1\n") and 'input = "voltage"' in text and "[parameters]" in text
    prof = rigs.load(str(path))
    assert prof.name == "candidate 11" and prof.parameters == p
