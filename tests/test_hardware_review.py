"""The review of the hardened link (issue 10 follow-up): one test per remaining defect,
in-process and deterministic (fake clocks, injected slow writers), each failing before its fix."""

from __future__ import annotations

import pytest
from test_export_timelines import pursuit_timeline

import qcontrol as qc
from qcontrol.export import build_table
from qcontrol.hardware import Adapter, Emulator, LoopbackPort, SessionTakenOver
from qcontrol.hardware.protocol import FrameDecoder, MsgType

LINK = dict(timeout_s=0.05, retries=3)


class FakeClock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


class TakenOverAt(LoopbackPort):
    """Another host OPENs the emulator right after this host's first frame of type ``when``;
    every frame this host sends is recorded (type names)."""

    def __init__(self, emulator: Emulator, when: MsgType) -> None:
        super().__init__(emulator)
        self.when, self.sent, self.second = when, [], None

    def write(self, data: bytes) -> int:
        kinds = [f.type for f in FrameDecoder().feed(data) if hasattr(f, "type")]
        self.sent += [MsgType(k).name for k in kinds]
        written = super().write(data)
        if self.second is None and self.when in kinds:
            self.second = Adapter(LoopbackPort(self.target), host_name="the second host", **LINK)
            self.second.status()  # its OPEN switches everything OFF and ends our session
        return written


@pytest.mark.parametrize(("window", "when"), [(4, MsgType.CHUNK), (1, MsgType.CHUNK), (1, MsgType.START)])
def test_a_takeover_is_session_taken_over_on_every_path_and_no_stop_goes_into_the_new_session(window, when):
    """The windowed upload mapped BAD_SESSION to DeviceRefused: the safety STOP then went out with the
    dead token and a false "STOP failed, units may still be ON" was printed."""
    table = build_table(pursuit_timeline(), policy="fifo")  # 39 rows: several CHUNKs of 8 rows
    emulator = Emulator(speed=1.0, clock=FakeClock())  # the run (if it starts) holds units ON
    port = TakenOverAt(emulator, when)
    host = Adapter(port, window=window, **LINK) if window > 1 else Adapter(port, **LINK)
    with pytest.raises(SessionTakenOver, match="opened by 'the second host'") as caught:
        host.run(table)
    assert caught.value.safety_outcome.startswith("STOP not sent: another host's session owns the device")
    after = port.sent[port.sent.index(when.name):]
    assert "STOP" not in after  # nothing into the second host's session
    assert emulator.device.session == 2 and emulator.device.state.name == "IDLE" and emulator.device.level == 0
    port.second.close()


# ---------------------------------------------------------------------- the watchdog's heartbeat
class Recorder(LoopbackPort):
    """A loopback that keeps every frame the host sent (to replay it later)."""

    def __init__(self, emulator: Emulator) -> None:
        super().__init__(emulator)
        self.frames: list[bytes] = []

    def write(self, data: bytes) -> int:
        self.frames += [part + b"\x00" for part in data.split(b"\x00") if part]
        return super().write(data)


class ScriptedPort:
    """What the emulator's serve loop reads: ``script(i)`` bytes on the ``i``-th read, each read
    stepping the fake clock by ``step_s``; replies are written nowhere (the host never reads)."""

    def __init__(self, clock: FakeClock, script, step_s: float = 0.05) -> None:
        self.clock, self.script, self.step_s, self.reads = clock, script, step_s, 0
        self.write_timeout = None
        self.in_waiting = 0

    def read(self, size: int) -> bytes:
        self.clock.now += self.step_s
        self.reads += 1
        return self.script(self.reads)

    def write(self, data: bytes) -> int:
        return len(data)


@pytest.mark.parametrize("kind", ["replayed", "stale", "anonymous", "garbage", "new"])
def test_only_valid_new_frames_of_the_session_feed_the_watchdog(kind):
    """A replayed last frame (answered from the reply cache), a stale one, an anonymous STATUS and
    garbage, sent every 0.1 s, must not keep units ON: the 2 s watchdog switches them OFF at most
    one loop step after 2 s.  A new valid frame of the session (control) does keep them ON."""
    from qcontrol.hardware.protocol import encode_frame

    clock = FakeClock()
    emulator = Emulator(clock=clock)
    port = Recorder(emulator)
    host = Adapter(port, **LINK)
    host.run(build_table(qc.Timeline(times=[0.0, 0.01], deltas=[2, 2])))  # ends holding level 4
    host.status()
    assert emulator.device.level == 4 and emulator.device.busy()
    seq = [host._seq]
    frames = {"replayed": lambda: port.frames[-1], "stale": lambda: port.frames[-3],
              "anonymous": lambda: encode_frame(MsgType.STATUS, 7),
              "garbage": lambda: b"\x01\x02\x03\x00"}

    def new_frame() -> bytes:
        seq[0] += 1
        return encode_frame(MsgType.STATUS, seq[0], token=host.token)

    make = frames.get(kind, new_frame)
    messages: list[str] = []
    emulator._on_message = messages.append
    scripted = ScriptedPort(clock, lambda i: make() if i % 2 == 0 else b"")
    emulator.serve(scripted, watchdog_s=2.0, max_seconds=5.0)
    watchdog = [m for m in messages if m.startswith("watchdog:")]
    if kind == "new":
        assert not watchdog and emulator.device.level == 4
    else:
        (line,) = watchdog
        assert emulator.device.level == 0 and float(line.split("last one ")[1].split(" s")[0]) <= 2.05 + 1e-9
