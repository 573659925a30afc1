"""The Binder / repo2docker environment (binder/): the same pins as environment.txt, a postBuild that
installs the package and warms numba's cache, and a Dockerfile that repo2docker generates from it.

``jupyter-repo2docker --no-build`` writes the Dockerfile without a docker daemon (checked offline);
the image itself is not built here (that needs docker and the network)."""
import os
import re
import shutil
import subprocess
import sys

import pytest

from pendcon_course.exercises.build import ROOT

BINDER = os.path.join(ROOT, "binder")


def _requirements(path, seen=()):
    """Pins of a requirements file, following ``-r`` includes relative to the including file."""
    pins = {}
    for line in open(path).read().splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        if line.startswith("-r"):
            inc = os.path.normpath(os.path.join(os.path.dirname(path), line[2:].strip()))
            assert inc not in seen, f"{path}: include loop"
            pins.update(_requirements(inc, seen + (inc,)))
            continue
        name, _, version = line.partition("==")
        assert version, f"{path}: '{line}' is not pinned exactly"
        pins[name.lower().replace("_", "-")] = version
    return pins


def test_binder_requirements_are_environment_txt():
    binder = _requirements(os.path.join(BINDER, "requirements.txt"))
    course = _requirements(os.path.join(ROOT, "environment.txt"))
    assert binder == course and len(course) > 100
    assert open(os.path.join(BINDER, "runtime.txt")).read().strip() == "python-3.11"


def test_postbuild_installs_the_package_and_its_warm_up_runs():
    path = os.path.join(BINDER, "postBuild")
    assert os.access(path, os.X_OK), "binder/postBuild must be executable"
    text = open(path).read()
    subprocess.run(["bash", "-n", path], check=True)
    assert re.search(r"pip install .*--no-deps -e \.", text)
    assert "python binder/warm_numba.py" in text
    out = subprocess.run([sys.executable, os.path.join(BINDER, "warm_numba.py")], capture_output=True,
                         text=True, timeout=300, env=dict(os.environ, MPLBACKEND="Agg"), cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert "numba cache warmed" in out.stdout


def test_repo2docker_generates_the_dockerfile():
    exe = shutil.which("jupyter-repo2docker", path=os.path.dirname(sys.executable) + os.pathsep
                       + os.environ.get("PATH", ""))
    if exe is None:
        pytest.skip("jupyter-repo2docker is not installed (it is pinned in environment.txt: make the venv)")
    out = subprocess.run([exe, "--no-build", "--debug", "--user-id", "1000", "--user-name", "jovyan", ROOT],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    docker = out.stdout
    assert docker.lstrip().startswith("FROM ")
    assert "python=3.11" in out.stderr                       # runtime.txt chose the interpreter
    # requirements.txt has an include, so it is installed after the repository is copied in
    copy = docker.index("COPY --chown=1000:1000 src/ ${REPO_DIR}/")
    pip = docker.index('pip install --no-cache-dir -r "binder/requirements.txt"')
    post = docker.index("RUN ./binder/postBuild")
    assert copy < pip < post
