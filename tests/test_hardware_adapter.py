"""The host adapter against the in-process emulator, with faults injected on the wire.

Wall time never decides an outcome here: runs execute in simulated time, and where a run
must take time the emulator gets a fake clock the test steps explicitly.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import re
import struct
import time

import control
import numpy as np
import pytest
from test_export_timelines import pursuit_timeline, saccade_timeline

import qcontrol as qc
from qcontrol.export import build_table, from_rest, quantization_report
from qcontrol.hardware import (
    Adapter,
    DeviceConfig,
    DeviceRefused,
    DeviceState,
    Emulator,
    FaultyPort,
    LinkLost,
    LinkTimeout,
    LoopbackPort,
    RunAborted,
    RunTimeout,
    WrongDevice,
    default_run_timeout,
)
from qcontrol.hardware.device import MIN_PAYLOAD
from qcontrol.hardware.protocol import ROWS_PER_CHUNK, Frame, FrameDecoder, Identity, MsgType

FAST_LINK = dict(timeout_s=0.05, retries=3)


class FakeClock:
    """A wall clock the test sets (``clock.now = ...``) for the emulator."""

    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def frame_type(frame: bytes) -> int:
    (decoded,) = FrameDecoder().feed(frame)
    return decoded.type


def chunk_offset(frame: bytes) -> int | None:
    (decoded,) = FrameDecoder().feed(frame)
    return struct.unpack("<I", decoded.payload[:4])[0] if decoded.type == MsgType.CHUNK else None


def nothing_ran(emulator: Emulator) -> bool:
    device = emulator.device
    return device.runs == 0 and device.log == [] and device.status().masks == (0, 0)


def assert_recovers(emulator: Emulator, table) -> None:
    """After a fault the same device accepts and runs the next upload on a clean link."""
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        report = host.run(table)
    assert report.matches_table and emulator.device.runs >= 1


@pytest.fixture(params=["saccade", "pursuit"])
def table(request):
    tl = saccade_timeline() if request.param == "saccade" else pursuit_timeline()
    return build_table(tl, policy="fifo")


def test_run_executes_exactly_the_table_and_reports_the_response(table):
    emulator = Emulator()
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        report = host.run(table)
    assert report.matches_table, report.mismatch
    assert [(r.tick, r.actuator, r.unit, r.state, r.level) for r in report.executed] == \
        [(t, a, u, s, lv) for t, _, a, u, s, lv in table.rows()]
    assert report.upload.frames == 2 + -(-table.n_rows // ROWS_PER_CHUNK)
    sim = report.simulation
    assert sim["final_level"] == table.final_level and sim["n_transitions"] == table.n_rows
    assert sim["plant_source"] == "host" and report.plant_note == ""
    assert "executed transitions equal the table" in report.to_text()


def _envelope_by_python_control(plant: qc.Plant, table) -> float:
    """Residual envelope (levels) at the last switch from python-control, independent of qcontrol.simulate:
    ZOH-discretised state space at the table tick (switches sit on grid points), free 2nd-order
    oscillation e(t) about the final level: envelope = sqrt(e^2 + ((de/dt + sigma e) / wd)^2)."""
    model = plant.for_move(table.initial_level, table.final_level)
    ss = model.to_state_space()
    discrete = control.sample_system(ss, table.tick_s, method="zoh")
    timeline = table.to_timeline()
    n = int(round(timeline.end_time / table.tick_s)) + 1
    u = np.full(n, float(timeline.initial_level))
    for t, d in zip(timeline.times, timeline.deltas, strict=True):
        u[int(round(t / table.tick_s)):] += d
    response = control.forced_response(discrete, T=np.arange(n) * table.tick_s, U=u, return_x=True)
    x_end = response.states[:, -1]
    a, c = np.asarray(ss.A), np.asarray(ss.C)
    e = float((c @ x_end)[0]) / model.degrees_per_level - table.final_level
    de = float((c @ a @ x_end)[0]) / model.degrees_per_level
    sigma, wd = model.decay_rate, model.damped_frequency
    return math.hypot(e, (de + sigma * e) / wd)


def test_the_simulated_residual_agrees_with_python_control_and_the_export_report():
    tl = saccade_timeline()  # 2nd order: one oscillatory mode, so the envelope is closed form
    table = build_table(tl, policy="fifo")
    emulator = Emulator()
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        sim = host.run(table).simulation
    independent = _envelope_by_python_control(tl.plant, table)
    assert sim["residual_levels"] == pytest.approx(independent, rel=1e-6, abs=1e-9)
    # and with the export's quantization report (same model, same snapped command)
    report = quantization_report(tl, table.tick_s)
    assert sim["residual_levels"] == pytest.approx(report.residual_quantized, rel=1e-3, abs=1e-9)
    assert sim["plant"] == report.plant.describe()


def test_the_emulator_simulates_on_the_tables_plant_not_its_own_default():
    tl = pursuit_timeline()  # designed for the 3rd-order plant
    table = build_table(tl, policy="fifo")
    emulator = Emulator()  # its own default: 2nd order
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        report = host.run(table)
    assert report.simulation["plant"].startswith("order 3") and report.simulation["plant_source"] == "host"
    assert report.simulation["residual_levels"] == pytest.approx(
        quantization_report(tl, table.tick_s).residual_quantized, rel=1e-3)
    # a table without a plant: simulated on the emulator's plant, and the report says so
    bare = build_table(tl.replace(plant=None), policy="fifo")
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        report = host.run(bare)
    assert report.simulation["plant_source"].startswith("emulator default")
    assert "the table carries no plant" in report.plant_note and report.plant_note in report.to_text()
    # an emulator --plant that differs from the host's: a note on the emulator side
    notes = []
    own = Emulator(plant=qc.Plant.thesis(pair=True), on_message=notes.append)
    with Adapter(LoopbackPort(own), **FAST_LINK) as host:
        host.run(table)
    assert any("replaces the emulator's --plant" in n for n in notes)


def test_a_zero_net_move_reports_strict_json_without_nan(tmp_path):
    pulse = build_table(qc.Timeline(times=[0.0, 0.05], deltas=[1, -1], plant=qc.Plant.thesis()))
    path = tmp_path / "report.json"
    emulator = Emulator(report_path=path)
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        report = host.run(pulse)

    def refuse(constant):
        raise AssertionError(f"non-standard JSON constant {constant}")

    (saved,) = json.loads(path.read_text(), parse_constant=refuse)
    assert saved["settling_time_s"] is None and saved["overshoot"] is None
    assert report.simulation["settling_time_s"] is None
    assert "settling n/a (no net move)" in report.to_text() and "nan" not in report.to_text()


# ---------------------------------------------------------------------- faults on the wire
# frame 0 of every adapter is its OPEN (the lone 0x00 before it is not a frame)
@pytest.mark.parametrize(("fault", "plan"), [
    ("corrupted bytes", lambda i, f: "corrupt" if i in (2, 4) else "pass"),
    ("dropped frames", lambda i, f: "drop" if i in (3, 5) else "pass"),
    ("duplicated frames", lambda i, f: "duplicate"),
])
def test_transient_faults_are_recovered_by_retries(table, fault, plan):
    emulator = Emulator()
    port = FaultyPort(LoopbackPort(emulator), plan)
    with Adapter(port, **FAST_LINK) as host:
        report = host.run(table)
    assert report.matches_table, fault
    assert emulator.device.runs == 1  # executed once, never twice
    assert len(emulator.device.log) == table.n_rows
    if fault == "duplicated frames":
        assert host.retransmissions == 0 and emulator.device.frames_handled > emulator.device.frames_executed
    else:
        assert host.retransmissions >= 2 and port.log.count("pass") == len(port.log) - 2


def test_persistent_corruption_gives_a_clear_error_and_runs_nothing(table):
    emulator = Emulator()
    port = FaultyPort(LoopbackPort(emulator),
                      lambda i, f: "corrupt" if frame_type(f) == MsgType.CHUNK else "pass")
    with Adapter(port, **FAST_LINK) as host, \
            pytest.raises(LinkTimeout, match=r"no valid reply to CHUNK of rows 0\.\..*4 request\(s\) reported "
                          r"damaged by the device \(NAK BAD_FRAME\)") as caught:
        host.run(table)
    assert nothing_ran(emulator) and emulator.device.frame_errors == 4
    assert "STOP sent after the error" in " ".join(caught.value.__notes__)
    assert emulator.device.state == DeviceState.IDLE  # the STOP discarded the half upload
    assert_recovers(emulator, table)


def test_a_chunk_that_never_arrives_gives_a_clear_error():
    table = build_table(pursuit_timeline(), policy="fifo")
    emulator = Emulator()
    port = FaultyPort(LoopbackPort(emulator),
                      lambda i, f: "drop" if chunk_offset(f) == ROWS_PER_CHUNK else "pass")
    with Adapter(port, **FAST_LINK) as host, \
            pytest.raises(LinkTimeout, match=rf"no reply to CHUNK of rows {ROWS_PER_CHUNK}\.\.38 .* 4 attempt"):
        host.upload(table)
    assert nothing_ran(emulator) and emulator.device.state == DeviceState.RECEIVING
    assert_recovers(emulator, table)


class SkippingAdapter(Adapter):
    """A buggy host that leaves out chunk 1 (rows 30..) of its upload."""

    def request(self, msg_type, payload=b"", *, what=None):
        if msg_type == MsgType.CHUNK and struct.unpack("<I", payload[:4])[0] == ROWS_PER_CHUNK:
            rows = (len(payload) - 4) // 8  # pretend it was acknowledged
            return Frame(1, MsgType.CHUNK | 0x80, 0, struct.pack("<I", ROWS_PER_CHUNK + rows))
        return super().request(msg_type, payload, what=what)


def test_a_missing_chunk_is_caught_by_the_device_and_nothing_runs():
    table = build_table(pursuit_timeline(), policy="fifo")
    emulator = Emulator()
    with SkippingAdapter(LoopbackPort(emulator), **FAST_LINK) as host, \
            pytest.raises(DeviceRefused, match="INCOMPLETE .only 30 of 39 rows received"):
        host.upload(table)
    assert nothing_ran(emulator)
    assert_recovers(emulator, table)


def test_device_unplugged_mid_upload_that_the_device_never_noticed(table):
    """The cable goes mid-upload; the device is not told (no hang-up signal on this link).  The
    next host's OPEN finds the half upload, discards it, and the next run is clean."""
    emulator = Emulator()
    port = FaultyPort(LoopbackPort(emulator),
                      lambda i, f: "unplug" if frame_type(f) == MsgType.CHUNK else "pass")
    with pytest.raises(LinkLost, match="device unplugged") as caught, Adapter(port, **FAST_LINK) as host:
        host.run(table)
    assert "STOP not sent: the link is gone" in " ".join(caught.value.__notes__)
    assert emulator.device.state == DeviceState.RECEIVING and nothing_ran(emulator)
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        host.status()
        assert host.session.found_state == DeviceState.RECEIVING
        assert host.status().state == DeviceState.IDLE and host.status().rows_expected == 0
        report = host.run(table)
    assert report.matches_table and emulator.device.runs == 1
    assert emulator.reports[-1]["transitions"] == [[t, a, u, s, lv] for t, _, a, u, s, lv in table.rows()]


def test_a_quick_replug_never_inherits_a_running_table():
    """High 1: the old host vanishes mid-run and a new one comes at once (no link-loss signal)."""
    table = build_table(pursuit_timeline(), policy="fifo")
    clock = FakeClock()
    emulator = Emulator(speed=1.0, clock=clock)
    old = Adapter(LoopbackPort(emulator), **FAST_LINK)
    old.upload(table)
    old.arm()
    old.start()
    clock.now = 0.2  # inside the 12th pulse: a unit is ON
    assert old.status().masks != (0, 0)
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as new:
        status = new.status()
        assert new.session.found_state == DeviceState.RUNNING and new.session.found_masks != (0, 0)
        assert status.state == DeviceState.IDLE and status.masks == (0, 0) and status.level == 0
        clock.now = 10.0  # long after the old table would have ended
        assert new.status().state == DeviceState.IDLE and emulator.device.runs == 0
    assert emulator.device.log[-1].safety and emulator.wait_for_reports()
    (cut,) = emulator.reports  # the old run appears, cut short by the new host's OPEN
    assert not cut["completed"] and cut["ended_by"] == "OPEN" and cut["rows_run"] < table.n_rows


class Silent:
    def feed(self, data: bytes) -> bytes:
        return b""


def test_timeout_when_nothing_answers():
    started = time.monotonic()
    with Adapter(LoopbackPort(Silent()), timeout_s=0.05, retries=2) as host, \
            pytest.raises(LinkTimeout, match=r"no reply to OPEN .* after 3 attempt\(s\) of 0.05 s"):
        host.identify()
    assert time.monotonic() - started < 5.0  # bounded: 3 x 0.05 s plus scheduling


def test_wrong_device_id_is_refused_before_any_upload(table):
    emulator = Emulator(DeviceConfig(device_id=7))
    with Adapter(LoopbackPort(emulator), expected_device_id=8, **FAST_LINK) as host, \
            pytest.raises(WrongDevice, match="expected id 8, found id 7"):
        host.run(table)
    assert emulator.device.status().rows_expected == 0 and nothing_ran(emulator)
    with Adapter(LoopbackPort(emulator), expected_device_id=7, **FAST_LINK) as host:
        assert host.run(table).matches_table


class NotOurs:
    def feed(self, data: bytes) -> bytes:
        from qcontrol.hardware.protocol import encode_frame

        frames = [f for f in FrameDecoder().feed(data) if isinstance(f, Frame)]
        return b"".join(encode_frame(f.type | 0x80, f.seq, b"ACME" + bytes(24)) for f in frames)


def test_a_device_speaking_another_dialect_is_refused():
    with Adapter(LoopbackPort(NotOurs()), **FAST_LINK) as host, \
            pytest.raises(WrongDevice, match="not a qcontrol"):
        host.identify()
    with Adapter(LoopbackPort(NotOurs()), session=False, **FAST_LINK) as host, \
            pytest.raises(WrongDevice, match="not a qcontrol PZT driver"):
        host.identify()


@dataclasses.dataclass(frozen=True)
class OtherConfig(DeviceConfig):
    """A device announcing another protocol version or actuator count in IDENTIFY."""

    actuators: int = 2
    protocol: int = 2

    def identity(self) -> Identity:
        return dataclasses.replace(super().identity(), actuators=self.actuators, protocol=self.protocol)


@pytest.mark.parametrize(("config", "message"), [
    (OtherConfig(protocol=3), "speaks protocol 3, this host speaks 2"),
    (OtherConfig(actuators=1), "drives 1 actuator"),
])
def test_identity_protocol_and_actuators_are_checked(config, message):
    with Adapter(LoopbackPort(Emulator(config)), **FAST_LINK) as host, \
            pytest.raises(WrongDevice, match=message):
        host.identify()


def test_chunks_follow_the_devices_max_payload():
    table = build_table(pursuit_timeline(), policy="fifo")
    emulator = Emulator(DeviceConfig(max_payload=68))
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        report = host.run(table)
    assert report.matches_table and report.identity.max_payload == 68
    assert report.upload.frames == 2 + -(-table.n_rows // 8)  # BEGIN, 5 chunks of <= 8 rows, VERIFY
    assert report.simulation is not None  # READ and WRITE pieces were sized by it as well


# ---------------------------------------------------------------------- what is never sent
def test_oversize_table_is_refused_on_the_host_and_by_the_device(table):
    emulator = Emulator(DeviceConfig(max_rows=5))
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        with pytest.raises(ValueError, match="more than the device's capacity of 5: not sent"):
            host.upload(table)
        assert emulator.device.status().rows_expected == 0
        with pytest.raises(DeviceRefused, match="TOO_LARGE"):  # the device guards itself too
            host.request(MsgType.BEGIN, table.header_bytes())
    assert nothing_ran(emulator)
    small = build_table(qc.Timeline(times=[0.0], deltas=[3]))
    assert_recovers(emulator, small)


def test_the_adapter_never_sends_a_table_outside_the_plant_bounds():
    table = build_table(qc.Timeline(times=[0.0, 0.01], deltas=[3, 2]))
    emulator = Emulator()
    narrow = qc.Plant.thesis().replace(max_level=4)
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        with pytest.raises(ValueError, match=r"row 4 commands level 5, outside the plant's bounds \[0, 4\]"):
            host.upload(table, plant=narrow)
    assert emulator.device.frames_handled == 2  # OPEN and IDENTIFY only: not one table byte sent


def test_a_pulse_shorter_than_the_devices_interval_is_refused_before_any_byte():
    """High 2: exported with --min-interval 0, the short pulse is refused by the adapter, not the device."""
    pulse = qc.Timeline(times=[0.0, 0.01, 0.01065], deltas=[1, 1, -1])
    table = build_table(pulse, min_interval_s=None)
    emulator = Emulator()
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        refusal = (r"not sent to device 1 .*unit 2\): toggles 0.65 ms after its previous toggle at t=0.01 s "
                   r"\(an ON pulse 0.65 ms wide\)")
        with pytest.raises(ValueError, match=refusal) as caught:
            host.run(table)
    assert "policy" in str(caught.value) and "fifo" in str(caught.value)  # unit 1 can be released instead
    assert emulator.device.frames_handled == 2 and emulator.device.state == DeviceState.IDLE
    lone = build_table(qc.Timeline(times=[0.0, 6.5e-4], deltas=[1, -1]), min_interval_s=None)
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        advice = r"no allocation policy can fix this.*min_on_time_s=0\.0009"
        with pytest.raises(ValueError, match=advice) as caught:
            host.upload(lone)
    assert "'fifo'" not in str(caught.value)
    # a coarser device limit: 20 device ticks per table tick of 20 us -> 45 table ticks
    coarse = build_table(qc.Timeline(times=[0.0, 6.5e-4], deltas=[1, -1]), tick_s="20us", min_interval_s=None)
    with Adapter(LoopbackPort(Emulator(DeviceConfig(min_interval_ticks=60))), **FAST_LINK) as host:
        assert host.run(coarse).matches_table  # 0.65 ms >= 0.6 ms


def test_a_table_beyond_the_devices_32_bit_clock_is_not_sent():
    far = build_table(qc.Timeline(times=[0.0, 60000.0], deltas=[2, -2]), tick_s="20us")
    emulator = Emulator()
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host, \
            pytest.raises(ValueError, match=r"t=60000.0 s is beyond the device's 32-bit run clock"):
        host.upload(far)
    assert emulator.device.frames_handled == 2


# ---------------------------------------------------------------------- runs: stop, abort, timeouts, triggers
def test_stop_interrupts_a_slow_run_at_a_known_instant():
    table = build_table(pursuit_timeline(), policy="fifo")
    clock = FakeClock()
    emulator = Emulator(speed=1.0, clock=clock)
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        host.upload(table)
        host.arm()
        host.start()
        clock.now = 0.15  # exactly 15000 ticks of simulated time
        assert host.status().clock_ticks == 15_000
        host.stop()
        status = host.status()
        rows = host.executed_rows()
    assert status.state == DeviceState.IDLE and status.masks == (0, 0) and status.level == 0
    normal = [(r.tick, r.unit) for r in rows if not r.safety]
    assert normal == [(t, u) for t, _, _, u, _, _ in table.rows() if t <= 15_000]
    assert all(r.tick == 15_000 and r.state == 0 for r in rows if r.safety)


class DropsTheLinkDuringTheRun(LoopbackPort):
    """A loopback whose device loses the link (watchdog, hang-up) after a few STATUS polls."""

    def __init__(self, emulator: Emulator, after: int) -> None:
        super().__init__(emulator)
        self.emulator, self.after, self.polls = emulator, after, 0

    def write(self, data: bytes) -> int:
        frames = [f for f in FrameDecoder().feed(data) if isinstance(f, Frame)]
        if any(f.type == MsgType.STATUS for f in frames):
            self.polls += 1
            if self.polls == self.after:
                self.emulator.lose_link("test: watchdog")
        return super().write(data)


def test_an_aborted_run_fails_at_once_naming_the_devices_error():
    table = build_table(pursuit_timeline(), policy="fifo")
    emulator = Emulator(speed=1.0, clock=FakeClock())  # the clock never moves: the run would never end
    started = time.monotonic()
    with Adapter(DropsTheLinkDuringTheRun(emulator, after=3), **FAST_LINK) as host, \
            pytest.raises(RunAborted, match=r"the run was aborted: the device is IDLE \(last error: "
                                            r"LINK_LOST\)"):
        host.run(table, timeout_s=60.0)
    assert time.monotonic() - started < 10.0  # not the 60 s timeout
    assert emulator.device.status().masks == (0, 0)


def test_a_run_that_does_not_end_times_out_and_the_adapter_sends_stop():
    table = build_table(pursuit_timeline(), policy="fifo")
    emulator = Emulator(speed=1.0, clock=FakeClock())
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host, \
            pytest.raises(RunTimeout, match=r"the run did not end within 0.2 s: the device is still "
                                            r"RUNNING") as caught:
        host.run(table, timeout_s=0.2)
    assert "STOP sent after the error" in " ".join(caught.value.__notes__)
    assert emulator.device.state == DeviceState.IDLE and emulator.device.status().masks == (0, 0)
    assert default_run_timeout(table) == pytest.approx(2.0 + 1.5 * 0.342)


def test_an_exception_on_the_host_during_the_run_sends_stop(monkeypatch):
    table = build_table(pursuit_timeline(), policy="fifo")
    emulator = Emulator(speed=1.0, clock=FakeClock())
    host = Adapter(LoopbackPort(emulator), **FAST_LINK)
    polls = itertools.count()
    real_status = host.status

    def interrupted():
        if next(polls) == 2:
            raise KeyboardInterrupt
        return real_status()

    monkeypatch.setattr(host, "status", interrupted)
    with pytest.raises(KeyboardInterrupt):
        host.run(table)
    assert emulator.device.state == DeviceState.IDLE and emulator.device.log[-1].safety


def test_start_on_a_software_trigger(table):
    emulator = Emulator()
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        report = host.run(table, trigger="software")
    assert report.matches_table


def test_start_on_the_hardware_trigger_waits_for_the_trigger_input():
    table = build_table(saccade_timeline())
    clock = FakeClock()
    emulator = Emulator(trigger_after_s=0.5, clock=clock)
    seen, sent = [], []
    port = FaultyPort(LoopbackPort(emulator), lambda i, f: (sent.append(frame_type(f)), "pass")[1])
    with Adapter(port, **FAST_LINK) as host:
        real_status = host.status

        def status():
            result = real_status()
            seen.append(result.state)
            clock.now += 0.1  # the camera's sync pulse comes 0.5 s after START
            return result

        host.status = status
        report = host.run(table, trigger="hardware")
    assert report.matches_table and seen.count(DeviceState.WAIT_TRIGGER) >= 4 and seen[-1] == DeviceState.DONE
    assert MsgType.TRIGGER not in sent and sent.count(MsgType.START) == 1  # the input started it
    # no trigger ever comes: a clear timeout, and STOP leaves the device IDLE
    never = Emulator()
    with Adapter(LoopbackPort(never), **FAST_LINK) as host, \
            pytest.raises(RunTimeout, match="the wait for the hardware trigger did not end within 0.2 s"):
        host.run(table, trigger="hardware", trigger_timeout_s=0.2)
    assert never.device.state == DeviceState.IDLE and never.device.runs == 0
    with pytest.raises(ValueError, match="trigger='camera' must be one of now, software, hardware"):
        Adapter(LoopbackPort(never)).run(table, trigger="camera")


def test_a_second_run_in_one_session_needs_the_initial_state():
    table = build_table(saccade_timeline())
    emulator = Emulator()
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        host.run(table)
        sent = host.frames_sent
        held = re.escape("the table starts from level 0 (units ON 0x0/0x0) but the device holds level 4 (units "
                         "ON 0xf/0x0, the end of its last run): not sent. Build the table from those units "
                         "(build_table(..., initial_units=[(0, 1), (0, 2), (0, 3), (0, 4)]))")
        with pytest.raises(ValueError, match=held):
            host.run(table)
        assert host.frames_sent == sent + 2  # IDENTIFY and STATUS: not one byte of the table
        assert emulator.device.state == DeviceState.DONE and emulator.device.level == 4  # no STOP either
        host.stop()
        assert host.run(table).matches_table
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:  # a new session starts from all OFF
        report = host.run(table)
        assert host.session.found_masks != (0, 0) and report.matches_table


def test_adapter_option_validation():
    for bad in (0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError,
                           match=rf"timeout_s={bad!r} must be a positive, finite number of seconds"):
            Adapter(LoopbackPort(Silent()), timeout_s=bad)
    with pytest.warns(DeprecationWarning, match="timeout_s"):
        assert Adapter(LoopbackPort(Silent()), timeout=0.25).timeout_s == 0.25  # the old name, one release
    with pytest.raises(ValueError, match="retries=-1 must be an integer >= 0"):
        Adapter(LoopbackPort(Silent()), retries=-1)


# ---------------------------------------------------------------- review 4b
def test_the_smallest_max_payload_a_device_may_announce_carries_a_whole_run():
    """24 bytes = BEGIN's table header: 2 rows per CHUNK, one log row per READ, and it all works."""
    table = build_table(pursuit_timeline(), policy="fifo")
    assert len(table.header_bytes()) == MIN_PAYLOAD == 24
    emulator = Emulator(DeviceConfig(max_payload=MIN_PAYLOAD))
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        report = host.run(table)
    assert report.matches_table and report.upload.frames == 2 + -(-table.n_rows // 2)
    assert report.simulation is not None


@dataclasses.dataclass(frozen=True)
class Announces(DeviceConfig):
    """A device whose IDENTIFY announces a max_payload it was not configured (validated) with."""

    announced: int = 23

    def identity(self) -> Identity:
        return dataclasses.replace(super().identity(), max_payload=self.announced)


@pytest.mark.parametrize("announced", [0, 12, 23])
def test_a_device_announcing_too_small_a_max_payload_is_refused_before_any_upload(announced):
    emulator = Emulator(Announces(announced=announced))
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        with pytest.raises(WrongDevice, match=rf"announces max_payload={announced} bytes; an upload needs "
                                              r">= 24 \(BEGIN carries the 24-byte table header\)"):
            host.run(build_table(saccade_timeline()))
        assert host.frames_sent == 2  # OPEN, IDENTIFY
    assert emulator.device.state == DeviceState.IDLE and emulator.device.frames_executed == 2


def test_a_table_from_another_level_is_refused_before_a_byte_of_it_is_sent():
    step = build_table(qc.Timeline.step(4, 8, plant=qc.Plant.thesis()))
    emulator = Emulator()
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        with pytest.raises(ValueError, match=re.escape(
                "the table starts from level 4 (units ON 0xf/0x0) but the device holds every unit OFF (level "
                "0, as every session starts): not sent. Send a timeline that starts at level 0, or prepend the "
                "move from rest 0 -> 4 (--from-rest of qcontrol send / export, on the timeline; "
                "qcontrol.export.from_rest)")) as caught:
            host.run(step)
        assert not getattr(caught.value, "__notes__", None)  # nothing to STOP: nothing was sent
        with pytest.raises(ValueError, match="the table starts from level 4"):
            host.upload(step)  # the upload alone refuses it too
        assert host.frames_sent == 4  # OPEN, IDENTIFY, STATUS (run), STATUS (upload)
    assert emulator.device.state == DeviceState.IDLE and nothing_ran(emulator)
    # the same command from rest runs, ends at level 8, and the simulation is of the whole of it
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        report = host.run(build_table(from_rest(qc.Timeline.step(4, 8, plant=qc.Plant.thesis()))))
    assert report.matches_table and report.status.level == 8 and emulator.reports[-1]["final_level"] == 8


def test_a_run_continues_from_the_units_the_device_holds():
    up = build_table(saccade_timeline(), policy="fifo")
    down = build_table(qc.Timeline(times=[0.0, 0.02], deltas=[-2, -2], initial_level=4), policy="fifo",
                       initial_units=up.final_units())
    emulator = Emulator()
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        assert host.run(up).matches_table
        held = (sum(1 << (u - 1) for _, u in up.final_units()), 0)
        assert host.start_units() == held == (0b111100, 0)  # fifo: units 3..6
        report = host.run(down)
    assert report.matches_table and report.status.level == 0 and emulator.device.runs == 2


@pytest.mark.parametrize(("option", "value"), [("timeout_s", math.nan), ("timeout_s", -1.0), ("timeout_s", 0),
                                               ("timeout_s", math.inf), ("trigger_timeout_s", -1.0),
                                               ("trigger_timeout_s", math.nan)])
def test_run_refuses_a_wait_that_would_never_or_at_once_time_out(option, value):
    emulator = Emulator()
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host, \
            pytest.raises(ValueError, match=rf"{option}={value!r} must be a positive, finite number of second"):
        host.run(build_table(saccade_timeline()), **{option: value})
    assert emulator.device.frames_executed == 0  # checked before the session even opened


def test_baud_rate_is_checked():
    for bad in (0, -9600, 9600.5, True):
        with pytest.raises(ValueError, match=rf"baudrate={bad!r} must be a positive integer"):
            Adapter.open("loop://", baudrate=bad)


class LosesReplies:
    """A device whose replies to the first ``n`` frames of a type never reach the host."""

    def __init__(self, emulator: Emulator, kind: MsgType, n: int = 1) -> None:
        self.emulator, self.kind, self.n = emulator, kind, n

    def feed(self, data: bytes) -> bytes:
        reply = self.emulator.feed(data)
        frames = [f for f in FrameDecoder().feed(data) if isinstance(f, Frame)]
        if self.n and any(f.type == self.kind for f in frames):
            self.n -= 1
            return b""
        return reply


def test_a_retried_open_keeps_its_session_number_and_what_the_device_had_found():
    emulator = Emulator()
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        host.run(build_table(saccade_timeline()))  # session 1 ends holding level 4
    with Adapter(LoopbackPort(LosesReplies(emulator, MsgType.OPEN)), **FAST_LINK) as host:
        host.status()
        assert host.retransmissions == 1
        assert host.session.session == 2 and host.session.found_state == DeviceState.DONE
        assert host.session.found_masks == (0b1111, 0)  # not 'IDLE with all units OFF' from a second OPEN
    assert emulator.device.session == 2 and emulator.device.level == 0


def test_counts_and_log_are_those_of_this_session_and_this_run():
    """A new session waiting for a trigger reports 0 rows executed, not the previous session's."""
    table = build_table(saccade_timeline())
    emulator = Emulator()
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        host.run(table)
    with Adapter(LoopbackPort(emulator), **FAST_LINK) as host:
        assert [(r.unit, r.state, r.safety) for r in host.executed_rows()] == \
            [(k, 0, True) for k in (1, 2, 3, 4)]  # only what this session's OPEN switched OFF
        with pytest.raises(RunTimeout, match=r"did not end within 0.1 s: the device is still WAIT_TRIGGER "
                                             r"\(0 transitions executed\)"):
            host.run(table, trigger="hardware", trigger_timeout_s=0.1)
        assert host.status().executed == 0 and host.executed_rows() == []  # the STOP after it: nothing ON
