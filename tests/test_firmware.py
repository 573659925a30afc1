"""The portable C device (firmware/): it compiles warning-free with no heap and no OS calls, its
host build behind the TCP shim passes rig-conformance like the emulator, and its Cortex-M build
fits the board's flash and RAM (skipped, with the reason, without gcc-arm-none-eabi)."""
import os
import re
import shutil
import subprocess

import pytest

from pendcon_course.rig.conformance import run
from tests.rig_helpers import _limit, settled  # noqa: F401

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FIRMWARE = os.path.join(ROOT, "firmware")
ALLOWED = {"sin", "exp", "log", "floor", "fabs", "memcpy", "memmove", "memset", "strlen"}
"""What the module may take from the C library: libm and the mem/str functions (no heap, no I/O)."""
FLASH_BUDGET = 32 * 1024    # [bytes] docs/firmware.md
RAM_BUDGET = 112 * 1024     # [bytes] of the 128 kB board, with a 4 kB stack

needs_cc = pytest.mark.skipif(not (shutil.which("cc") or shutil.which("gcc")) or not shutil.which("make"),
                              reason="no C compiler or make (.ci/run installs gcc and make)")


def _make(target, build, **env):
    r = subprocess.run(["make", "-C", FIRMWARE, target, f"BUILD={build}"], capture_output=True,
                       text=True, timeout=120, env={**os.environ, **env})
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout


@needs_cc
def test_module_compiles_cleanly_without_heap_or_os(tmp_path):
    _make("check", tmp_path)
    nm = subprocess.run(["nm", "-u", str(tmp_path / "pendcon_module.o")], capture_output=True,
                        text=True, check=True).stdout
    undefined = {line.split()[-1] for line in nm.splitlines() if line.strip()}
    assert undefined <= ALLOWED, f"the module needs {sorted(undefined - ALLOWED)}"


@pytest.fixture(scope="module")
def shim(tmp_path_factory):
    if not (shutil.which("cc") or shutil.which("gcc")) or not shutil.which("make"):
        pytest.skip("no C compiler or make (.ci/run installs gcc and make)")
    build = tmp_path_factory.mktemp("fw")
    _make("host", build)
    p = subprocess.Popen([str(build / "pendcon_shim"), "--port", "0"], stdout=subprocess.PIPE, text=True)
    line = p.stdout.readline()
    m = re.match(r"pendcon-shim: listening on (\d+)", line)
    assert m, line
    yield f"socket://127.0.0.1:{m.group(1)}"
    p.terminate()
    p.wait(5)


@needs_cc
def test_c_device_passes_the_conformance_suite(shim):
    report = settled(run(shim), shim)
    bad = [(r.name, r.seen) for r in report.results if r.status != "pass"]
    assert not bad, bad
    assert report.device["name"] == "pendcon-c-shim" and report.device["simulated"]


@needs_cc
def test_shim_refuses_a_bad_port(tmp_path):
    _make("host", tmp_path)
    r = subprocess.run([str(tmp_path / "pendcon_shim"), "--port", "70000"],
                       capture_output=True, text=True, timeout=10)
    assert r.returncode == 2 and r.stderr.strip() == "error: --port wants 0-65535, got 70000"


@pytest.mark.skipif(not shutil.which("arm-none-eabi-gcc"),
                    reason="arm-none-eabi-gcc missing (Debian: gcc-arm-none-eabi libnewlib-arm-none-eabi; "
                           ".ci/run installs them)")
def test_cortex_m_build_fits_flash_and_ram(tmp_path):
    out = _make("cortex-m", tmp_path)
    m = re.search(r"^\s*(\d+)\s+(\d+)\s+(\d+)\s+\d+\s+[0-9a-f]+\s+\S*pendcon\.elf", out, re.M)
    assert m, out
    text, data, bss = map(int, m.groups())
    flash, ram = text + data, data + bss
    print(f"Cortex-M4F: flash {flash} bytes, RAM {ram} bytes (incl. the 4 kB stack)")
    assert flash <= FLASH_BUDGET and ram <= RAM_BUDGET, (flash, ram)
    syms = subprocess.run(["arm-none-eabi-nm", str(tmp_path / "cortex-m" / "pendcon.elf")],
                          capture_output=True, text=True, check=True).stdout
    assert not re.search(r"\b(malloc|_malloc_r|free|printf|_sbrk)\b", syms)
