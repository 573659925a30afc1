"""Rig profiles: loading, validation (one line, exit 2), --rig / PENDCON_RIG on the command line."""
import math
import os
import subprocess
import sys
from dataclasses import fields

import pytest

from pendcon_course import parameters, rigs
from pendcon_course.parameters import COURSE, PlantParameters

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _cli(*args, env=None):
    e = {k: v for k, v in os.environ.items() if k != rigs.ENV}
    e.update(env or {})
    return subprocess.run([sys.executable, "-m", "pendcon_course", *args], capture_output=True, text=True,
                          cwd=ROOT, env=e, timeout=120)


def _write(tmp_path, text, name="r.toml"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def test_course_profile_changes_nothing_and_is_the_default():
    assert rigs.course().parameters == COURSE == PlantParameters()
    assert os.environ.get(rigs.ENV) is None and parameters.NOMINAL == COURSE


def test_variants_are_the_bundled_profiles():
    assert parameters.STRONG_MOTOR == COURSE.with_(c_a=0.25)
    assert parameters.FORMER_COURSE == COURSE.with_(m1=0.60, l1=0.10, J1S=0.0060, L=0.25, m2=0.15, l2=0.18,
                                                   J2S=0.00162, r_phi_c=0.010, c_a=0.10)
    sl = rigs.bundled("short_link").parameters
    assert parameters.SHORT_LINK_CANDIDATE == sl and sl.L == pytest.approx(0.12502)
    assert rigs.bundled("strong_motor").given == ("c_a",)


def test_every_bundled_profile_loads_and_roundtrips(tmp_path):
    for name in rigs.BUNDLED:
        if name == "other_lab" and "J_rotor1" not in {f.name for f in fields(PlantParameters)}:
            continue  # needs the rotor terms of the model
        prof = rigs.bundled(name)
        back = rigs.save(tmp_path / f"{name}.toml", prof.parameters, prof.name)
        assert back.parameters == prof.parameters and back.name == prof.name, name


def test_hash_follows_content(tmp_path):
    a = rigs.load(_write(tmp_path, 'pendcon-rig = 1\nname = "a"\n[parameters]\nm1 = 0.5\n', "a.toml"))
    b = rigs.load(_write(tmp_path, 'pendcon-rig = 1\nname = "a"\n[parameters]\nm1 = 0.51\n', "b.toml"))
    assert a.sha256 != b.sha256 and len(a.sha256) == 64
    assert a.parameters.m1 == 0.5 and a.parameters.m2 == COURSE.m2


BAD = [
    ('name = "x"\n', "missing 'pendcon-rig"),
    ('pendcon-rig = 2\n', "unsupported pendcon-rig"),
    ('pendcon-rig = 1\ncolour = "red"\n', "unknown key 'colour'"),
    ('pendcon-rig = 1\n[parameters]\nmass1 = 0.5\n', "unknown parameter 'mass1'"),
    ('pendcon-rig = 1\n[parameters]\nm1 = "heavy"\n', "must be a number"),
    ('pendcon-rig = 1\n[parameters]\nm1 = true\n', "must be a number"),
    ('pendcon-rig = 1\n[parameters]\nm2 = -0.1\n', "a mass must be finite and >= 0"),
    ('pendcon-rig = 1\n[parameters]\nl2 = nan\n', "a length must be finite"),
    ('pendcon-rig = 1\n[parameters]\nJ2S = -1e-3\n', "an inertia must be finite and >= 0"),
    ('pendcon-rig = 1\n[parameters]\nr_phi_v = -0.001\n', "a friction coefficient must be finite"),
    ('pendcon-rig = 1\n[parameters]\nr_psi_c = inf\n', "a friction coefficient must be finite"),
    ('pendcon-rig = 1\ninput = "current"\n', "unknown input 'current'"),
    ('pendcon-rig = 1\n[parameters\n', "not valid TOML"),
]


@pytest.mark.parametrize("text,why", BAD)
def test_bad_profiles_are_refused_with_one_line(tmp_path, text, why):
    path = _write(tmp_path, text)
    with pytest.raises(rigs.RigError) as exc:
        rigs.load(path)
    msg = str(exc.value)
    assert msg.startswith(path + ":") and why in msg and "\n" not in msg


def test_cli_refuses_a_bad_profile_everywhere(tmp_path):
    path = _write(tmp_path, 'pendcon-rig = 1\n[parameters]\nm1 = -2.0\n')
    for args, env in ((["rig", "show", path], None), (["simulate", "data/step_fast.csv", "-o",
                                                       str(tmp_path / "o.csv"), "--rig", path], None),
                      (["simulate", "data/step_fast.csv", "-o", str(tmp_path / "o.csv")], {rigs.ENV: path})):
        proc = _cli(*args, env=env)
        assert proc.returncode == 2, (args, proc.stderr)
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and path in lines[0] and "mass" in lines[0], proc.stderr


def test_rig_show_lists_every_parameter_with_unit_and_source(tmp_path):
    path = _write(tmp_path, 'pendcon-rig = 1\nname = "lab B"\n[parameters]\nm2 = 0.2\n')
    out = _cli("rig", "show", path).stdout
    assert "rig: lab B" in out
    rows = {line.split()[0]: line for line in out.splitlines()[6:]}
    for f in fields(PlantParameters):
        if f.name != "input":
            assert f.name in rows, f.name
    assert "profile r.toml" in rows["m2"] and "0.2" in rows["m2"]
    assert "course:" in rows["m1"] and " kg " in rows["m1"]


def test_rig_option_and_variable_move_the_simulation(tmp_path):
    """The same input simulated on the course's rig and on a rig with half the torque constant: the
    early response of a step is (to first order) proportional to the torque, so it halves."""
    path = _write(tmp_path, f'pendcon-rig = 1\nname = "weak"\n[parameters]\nc_a = {COURSE.c_a / 2!r}\n')
    import numpy as np
    from pendcon_course import dataio

    outs = {}
    for key, args, env in (("course", [], None), ("opt", ["--rig", path], None), ("env", [], {rigs.ENV: path}),
                           ("before", None, None)):
        out = str(tmp_path / f"{key}.csv")
        argv = (["--rig", path, "simulate", "data/step_fast.csv", "-o", out] if args is None else
                ["simulate", "data/step_fast.csv", "-o", out, *args])
        proc = _cli(*argv, env=env)
        assert proc.returncode == 0, proc.stderr
        outs[key] = dataio.load(out).phi
    assert np.array_equal(outs["opt"], outs["env"]) and np.array_equal(outs["opt"], outs["before"])
    n = -1  # 38 ms into an 8 V step: the angle is small, gravity and friction barely matter yet
    ratio = outs["opt"][n] / outs["course"][n]
    assert ratio == pytest.approx(0.5, rel=0.05)


def test_main_in_process_with_another_rig_runs_it_fresh(tmp_path):
    from pendcon_course import dataio
    from pendcon_course.cli import main

    path = _write(tmp_path, f'pendcon-rig = 1\nname = "weak"\n[parameters]\nc_a = {COURSE.c_a / 2!r}\n')
    assert main(["simulate", "data/step_fast.csv", "-o", str(tmp_path / "a.csv"), "--rig", path]) == 0
    assert main(["simulate", "data/step_fast.csv", "-o", str(tmp_path / "b.csv")]) == 0
    assert os.environ.get(rigs.ENV) is None  # the caller's environment is kept
    a, b = dataio.load(tmp_path / "a.csv").phi, dataio.load(tmp_path / "b.csv").phi
    assert a[-1] / b[-1] == pytest.approx(0.5, rel=0.05)


def test_torque_rig_without_u_max_has_no_limit(tmp_path):
    if "input" not in {f.name for f in fields(PlantParameters)}:
        pytest.skip("the model has no torque input yet")
    prof = rigs.load(_write(tmp_path, 'pendcon-rig = 1\ninput = "torque"\n'))
    assert prof.input == "torque" and math.isinf(prof.parameters.u_max)


def test_regenerating_the_course_data_refuses_another_rig(tmp_path):
    """data/ is made by the course's own reference rig: with another rig active the regeneration commands
    refuse (one line, exit 2) instead of writing another rig's recordings over the course's."""
    path = rigs.bundled("strong_motor").path
    for module in ("pendcon_course.identification.regenerate", "pendcon_course.designs.recordings",
                   "pendcon_course.oscillatory.recordings"):
        e = {**os.environ, rigs.ENV: path}
        proc = subprocess.run([sys.executable, "-m", module, "--out" if "recordings" in module else "--data",
                               str(tmp_path)], capture_output=True, text=True, cwd=ROOT, env=e, timeout=120)
        assert proc.returncode == 2 and "PENDCON_RIG" in proc.stderr and not list(tmp_path.iterdir()), module
