"""rig-conformance: every check passes on the emulator, each deliberately broken device is caught
by the check named for its rule, the command line speaks exit codes and JSON, and every check
points at a section of docs/rig-protocol.md."""
import json
import os
import re

import pytest

from pendcon_course import cli
from pendcon_course.rig.conformance import CHECKS, run
from pendcon_course.rig.conformance.broken import VARIANTS, emulator as broken_emulator
from pendcon_course.rig.emulator import Emulator
from tests.rig_helpers import _limit, settled  # noqa: F401

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope="module")
def emu():
    e = Emulator(0, seed=3).start()
    yield e
    e.stop()


def test_emulator_passes_every_check(emu):
    report = settled(run(emu.url), emu.url)
    bad = [(r.name, r.seen) for r in report.results if r.status != "pass"]
    assert not bad, bad                         # a simulated device can be checked for everything
    assert [r.name for r in report.results][-2:] == ["nak-messages", "device-frames-valid"]
    assert {r.name for r in report.results} == {c.name for c in CHECKS}
    assert report.device["version"] == 1 and report.device["simulated"]


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_each_broken_device_is_caught_by_its_check(name):
    v = VARIANTS[name]
    e = broken_emulator(name).start()
    try:
        report = run(e.url, only=[v.caught_by])
    finally:
        e.stop()
    assert report.failed() == [v.caught_by], (name, [(r.name, r.status, r.seen) for r in report.results])


def test_command_line_json_and_exit_codes(emu, capsys):
    code = cli.main(["rig-conformance", emu.url, "--json", "--check", "hello-info",
                     "--check", "unknown-type-nak1"])
    out, err = capsys.readouterr()
    doc = json.loads(out)                        # exactly one JSON object on stdout
    assert code == 0 and doc["passed"] and doc["counts"] == {"pass": 2, "fail": 0, "skip": 0}
    assert [c["section"] for c in doc["checks"]] == ["1.3", "3.1"]
    assert "free to move" in err
    code = cli.main(["rig-conformance", "socket://127.0.0.1:1"])
    out, err = capsys.readouterr()
    assert code == 2 and err.startswith("error: socket://127.0.0.1:1: cannot open") and err.count("\n") == 1
    code = cli.main(["rig-conformance", emu.url, "--check", "no-such-check"])
    out, err = capsys.readouterr()
    assert code == 2 and "unknown check(s) no-such-check" in err


def test_a_failing_device_exits_1(capsys):
    e = broken_emulator("executes_duplicates").start()
    try:
        code = cli.main(["rig-conformance", e.url, "--check", "duplicate-not-rerun"])
    finally:
        e.stop()
    out, _ = capsys.readouterr()
    assert code == 1 and "FAIL" in out and "duplicate-not-rerun" in out


def test_every_check_names_a_section_of_the_document():
    text = open(os.path.join(ROOT, "docs", "rig-protocol.md"), encoding="utf-8").read()
    headings = set(re.findall(r"^#{2,3} (\d+(?:\.\d+)?)[ .]", text, re.M))
    for c in CHECKS:
        assert c.section in headings, f"check {c.name}: section {c.section} not in the document"
        assert f"`{c.name}`" in text, f"check {c.name} is not listed in the document's section 10"
    assert "pendcon_course/" not in text and ".py" not in text   # self-contained: no source references


def test_host_refuses_another_protocol_version_and_a_busy_device(emu):
    """Protocol section 8 (a version-1 host refuses any other version, without arming) and 1.2 (the
    course's host reports NAK 12 when another host holds the device)."""
    from pendcon_course.rig import RigError, connect
    from pendcon_course.rig.device import Device

    class Version2(Device):
        def info(self):
            i = super().info()
            i.version = 2
            return i

    e = Emulator(0, seed=3, device_factory=lambda pend, ts: Version2(pend, ts)).start()
    try:
        with pytest.raises(RigError, match="protocol version 2, this host version 1; not armed"):
            connect(e.url).open()
        assert not e.device.armed
    finally:
        e.stop()
    first = connect(emu.url).open()
    try:
        first.arm()
        with pytest.raises(RigError, match="another host is connected"):
            connect(emu.url, timeout=3.0).open()
        st = first.status()
        assert st.armed and st.fault == "none"          # the first host noticed nothing
    finally:
        first.close()


class PtyBridge:
    """A serial port for the suite: a pseudo-terminal whose master side is relayed to one TCP
    connection to the emulator. Like a plain UART it cannot tell the device that the host closed
    the port (the bridge keeps the slave open), so a disconnect reaches the device as silence."""

    def __init__(self, port):
        import pty
        import socket
        import threading
        import tty
        self.master, self.slave = pty.openpty()
        tty.setraw(self.slave)
        self.path = os.ttyname(self.slave)
        self.sock = socket.create_connection(("127.0.0.1", port))
        self.stop = threading.Event()
        self.threads = [threading.Thread(target=f, daemon=True) for f in (self._up, self._down)]
        for t in self.threads:
            t.start()

    def _up(self):
        import select
        while not self.stop.is_set():
            r, _, _ = select.select([self.master], [], [], 0.05)
            if r:
                try:
                    self.sock.sendall(os.read(self.master, 65536))
                except OSError:
                    return

    def _down(self):
        self.sock.settimeout(0.05)
        while not self.stop.is_set():
            try:
                data = self.sock.recv(65536)
            except TimeoutError:
                continue
            except OSError:
                return
            if not data:
                return
            os.write(self.master, data)

    def close(self):
        self.stop.set()
        self.sock.close()
        for t in self.threads:
            t.join(2)
        os.close(self.master)
        os.close(self.slave)


@pytest.mark.skipif(not hasattr(os, "openpty"), reason="needs a POSIX pseudo-terminal")
def test_suite_runs_over_a_serial_port(emu):
    bridge = PtyBridge(emu.port)
    try:
        report = settled(run(bridge.path), bridge.path)
    finally:
        bridge.close()
    status = {r.name: (r.status, r.seen) for r in report.results}
    assert status.pop("single-host")[0] == "skip"               # one host per serial port
    assert status.pop("reconnect-served")[0] == "skip"
    assert "fault 3" in status["latch-survives-reconnect"][1]   # the watchdog saw the host leave
    assert all(s == "pass" for s, _ in status.values()), {k: v for k, v in status.items() if v[0] != "pass"}
