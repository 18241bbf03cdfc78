"""Issue 10 over real pseudo-terminals, where the timing matters: a reply-ignoring flood
against the emulator process (the watchdog still fires on time, a new host gets in at
once afterwards) and the exclusive open of a port.

Bounded, generous waits (robust under CPU load); the figures the issue asks for are
measured by ``benchmarks/bench_hardware.py --attack``.
"""

from __future__ import annotations

import os
import time

import pytest
from test_export_timelines import saccade_timeline
from test_hardware_pty import LINK, EmulatorOnPty

from qcontrol.cli import main
from qcontrol.export import build_table
from qcontrol.hardware import Adapter, DeviceState
from qcontrol.hardware.protocol import NakCode

pytestmark = pytest.mark.skipif(not hasattr(os, "openpty"), reason="needs POSIX pseudo-terminals")


@pytest.mark.slow
def test_a_reply_ignoring_flood_cannot_keep_units_on_and_a_new_host_gets_in_at_once(tmp_path):
    """The host ends a run holding level 4, then writes ``01 00`` (each a damaged frame, each
    answered by a NAK) for 3 s without reading a byte.  The watchdog (2 s) switches everything
    OFF at most 2.1 s after the last valid frame (measured by the emulator's own clock), and
    after the flood a new host's session is open within 1 s."""
    emu = EmulatorOnPty(tmp_path)
    try:
        host = Adapter.open(emu.path, **LINK)
        assert host.run(build_table(saccade_timeline())).matches_table
        assert host.status().level == 4  # the last valid frame
        fd = host.port.fd
        os.set_blocking(fd, False)
        flood, sent, started = b"\x01\x00" * 2048, 0, time.monotonic()
        while time.monotonic() - started < 3.0:
            try:
                sent += os.write(fd, flood)
            except BlockingIOError:
                time.sleep(0.001)
        line = emu.wait_for("watchdog:", timeout=10.0)
        host.close()  # the flood stops (a hang-up)
        stopped = time.monotonic()
        late = float(line.split("last one ")[1].split(" s")[0])
        assert sent > 40_000 and 2.0 <= late <= 2.1, line
        with Adapter.open(emu.path, **LINK) as second:
            info = second.open_session()
            connected = time.monotonic() - stopped
            status = second.status()
        assert connected < 1.0
        assert info.found_error == NakCode.LINK_LOST and info.found_masks == (0, 0)
        assert status.state == DeviceState.IDLE and status.level == 0
    finally:
        emu.close()


def test_a_second_host_cannot_open_the_port_while_the_first_has_it(tmp_path):
    emu = EmulatorOnPty(tmp_path)
    try:
        with Adapter.open(emu.path, **LINK) as first:
            first.status()
            with pytest.raises(OSError, match="another program has it open"):
                Adapter.open(emu.path, **LINK)
            assert first.status().session == 1  # untouched
        with Adapter.open(emu.path, **LINK) as second:  # once the first let go
            assert second.status().session == 2
    finally:
        emu.close()


def test_link_test_against_the_emulator_process(tmp_path, capsys):
    """What a user runs first on new hardware: RTT, a fault-free and a fault-injected upload,
    both verified, nothing run, every unit OFF afterwards."""
    emu = EmulatorOnPty(tmp_path)
    try:
        assert main(["link-test", "--port", emu.path, "--pings", "20", "--window", "4"]) == 0
        out = capsys.readouterr().out.splitlines()
        assert out[0].startswith("device 1 (qcontrol PZT driver emulator), protocol 2")
        assert out[1].startswith("round trip (STATUS, n=20): median ")
        assert out[2].startswith("fault-free upload: 256 rows in ") and " 0 resends" in out[2]
        assert out[3].startswith("fault-injected (drop, corrupt, duplicate) upload: 256 rows")
        assert " 0 resends" not in out[3] and "verified by the device" in out[3]
        assert out[4].startswith("link OK")
        with Adapter.open(emu.path, session=False, **LINK) as probe:
            status = probe.status()
        assert status.runs == 0 and status.masks == (0, 0) and status.state == DeviceState.IDLE
    finally:
        emu.close()
