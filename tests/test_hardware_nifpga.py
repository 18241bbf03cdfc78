"""NI-FPGA backend — TESTED AGAINST A FAKE SESSION ONLY (no NI hardware here).

The fake's "FPGA side" rebuilds the protocol's BEGIN / CHUNK / VERIFY from the registers
and the DMA FIFO words and feeds them to the same :class:`Device` rules the emulator uses,
so a wrongly packed FIFO word or header register fails the device's row checks or CRC.
"""

from __future__ import annotations

import collections
import struct
import sys

import pytest
from test_export_timelines import pursuit_timeline, saccade_timeline

from qcontrol.export import build_table
from qcontrol.export.wire import HEADER_STRUCT
from qcontrol.hardware import Device, DeviceConfig, DeviceRefused, DeviceState, RunAborted
from qcontrol.hardware.nifpga import FpgaNames, NiFpgaTarget, pack_rows_u64, unpack_row_u64
from qcontrol.hardware.protocol import ROWS_PER_CHUNK, FrameDecoder, MsgType, Nak, encode_frame


class Register:
    def __init__(self, fpga, name):
        self.fpga, self.name = fpga, name

    def read(self):
        return self.fpga.read(self.name)

    def write(self, value):
        self.fpga.write(self.name, value)


class Fifo:
    def __init__(self, fpga):
        self.fpga = fpga

    def write(self, data, timeout_ms):
        assert timeout_ms > 0
        self.fpga.words += list(data)


ReadValues = collections.namedtuple("ReadValues", ["data", "elements_remaining"])  # as nifpga's FIFO.read


class LogFifo:
    """Target-to-host FIFO: the executed rows, packed like the table FIFO."""

    def __init__(self, fpga):
        self.fpga = fpga

    def read(self, number_of_elements, timeout_ms):
        assert timeout_ms > 0
        words = [r.tick << 32 | r.actuator << 24 | r.unit << 16 | (r.state | 0x80 * r.safety) << 8
                 | (r.level & 0xFF) for r in self.fpga.device.log]
        return ReadValues(words[:number_of_elements], max(0, len(words) - number_of_elements))


class FakeSession:
    """nifpga.Session look-alike: ``registers[name]``, ``fifos[name]``, ``close()``."""

    def __init__(self, config: DeviceConfig | None = None):
        self.device = Device(config or DeviceConfig(device_id=42))
        self.values: dict[str, int] = {}
        self.words: list[int] = []
        self.seq = 0
        self.closed = False
        names = FpgaNames()
        self.registers = {v: Register(self, v) for v in vars(names).values()}
        self.fifos = {names.fifo: Fifo(self), names.log_fifo: LogFifo(self)}

    def _request(self, kind, payload=b""):
        self.seq += 1
        (reply,) = FrameDecoder().feed(self.device.receive(encode_frame(kind, self.seq, payload)))
        return Nak.unpack(reply.payload).code if reply.type == MsgType.NAK else 0

    def read(self, name):
        d, status = self.device, self.device.status()
        live = {"DeviceID": d.config.device_id, "DeviceTickNs": d.config.tick_ns, "Capacity": d.config.max_rows,
                "DeviceUnits": d.config.units_per_actuator,
                "DeviceMinIntervalTicks": d.config.min_interval_ticks,
                "State": int(status.state), "RowsReceived": status.rows_received,
                "RowsExecuted": status.executed,
                "Level": status.level, "Mask0": status.masks[0], "Mask1": status.masks[1]}
        return live.get(name, self.values.get(name, 0))

    def write(self, name, value):
        self.values[name] = value
        if name != "Command" or value == 0:
            return
        v = self.values
        error = 0
        if value == 1:  # verify: header registers + FIFO words -> BEGIN, CHUNKs, VERIFY
            header = HEADER_STRUCT.pack(v["TickNs"], v["NRows"], v["InitialLevel"], v["MinLevel"],
                                        v["MaxLevel"], self.device.config.units_per_actuator, v["InitialMask0"],
                                        v["InitialMask1"], v["MinIntervalTicks"])
            error = self._request(MsgType.BEGIN, header)
            rows = [struct.pack("<IBBBb", w >> 32, w >> 24 & 0xFF, w >> 16 & 0xFF, w >> 8 & 0xFF,
                                (w & 0xFF) - 256 * (w & 0x80 > 0)) for w in self.words]
            self.words = []
            for start in range(0, len(rows), ROWS_PER_CHUNK):
                error = error or self._request(MsgType.CHUNK, struct.pack("<I", start)
                                               + b"".join(rows[start:start + ROWS_PER_CHUNK]))
            error = error or self._request(MsgType.VERIFY, struct.pack("<I", v["ExpectedCRC"]))
        elif value == 2:
            error = self._request(MsgType.ARM)
        elif value in (3, 4):
            error = self._request(MsgType.START, bytes([value - 3]))
            self.device.run_to_end()
        elif value == 5:
            error = self._request(MsgType.STOP)
        elif value == 6:
            error = self._request(MsgType.TRIGGER)
            self.device.run_to_end()
        elif value == 99:  # a firmware with an error code this host does not know
            error = 99
        self.values["Error"] = error
        self.values["Command"] = 0

    def close(self):
        self.closed = True


@pytest.mark.parametrize("make", [saccade_timeline, pursuit_timeline], ids=["saccade", "pursuit"])
def test_fake_fpga_runs_the_table_from_the_fifo(make):
    table = build_table(make(), policy="fifo")
    session = FakeSession()
    target = NiFpgaTarget(session)
    assert target.identify().device_id == 42
    assert target.upload(table).crc32 == table.checksum()
    assert target.status().state == DeviceState.VERIFIED
    target.arm()
    target.start()
    executed = [(r.tick, r.actuator, r.unit, r.state, r.level) for r in session.device.log]
    assert executed == [(t, a, u, s, lv) for t, _, a, u, s, lv in table.rows()]
    assert target.status().level == table.final_level
    target.stop()
    assert target.status().masks == (0, 0)
    target.close()
    assert session.closed


def test_fifo_words_carry_negative_levels():
    from qcontrol import Plant, Timeline

    table = build_table(Timeline(times=[0.0, 0.01], deltas=[-3, 1], min_level=-16),
                        plant=Plant.thesis(pair=True))
    words = pack_rows_u64(table)
    assert [w & 0xFF for w in words] == [0xFF, 0xFE, 0xFD, 0xFE]
    session = FakeSession()
    NiFpgaTarget(session).upload(table)
    assert session.device.state == DeviceState.VERIFIED


def test_fpga_refusals_surface_as_device_errors():
    table = build_table(pursuit_timeline())
    target = NiFpgaTarget(FakeSession(DeviceConfig(max_rows=10_000, min_interval_ticks=0)))
    target.upload(table)
    with pytest.raises(DeviceRefused, match="START.*BAD_STATE"):
        target.start()  # not armed


def test_missing_extra_gives_an_install_hint(monkeypatch):
    monkeypatch.setitem(sys.modules, "nifpga", None)
    with pytest.raises(ImportError, match=r"pip install 'qcontrol\[nifpga\]'"):
        NiFpgaTarget.open("table.lvbitx", "RIO0")


def test_pack_rows_layout():
    table = build_table(saccade_timeline())
    for word, (tick, _, a, u, s, lv) in zip(pack_rows_u64(table), table.rows(), strict=True):
        fields = (word >> 32, word >> 24 & 0xFF, word >> 16 & 0xFF, word >> 8 & 0xFF, word & 0xFF)
        assert fields == (tick, a, u, s, lv)


@pytest.mark.parametrize("trigger", [None, "software"])
def test_fake_fpga_runs_through_the_shared_run_sequence(trigger):
    table = build_table(pursuit_timeline(), policy="fifo")
    session = FakeSession()
    report = NiFpgaTarget(session).run(table, trigger=trigger)
    assert report.matches_table and report.status.state == DeviceState.DONE
    assert [(r.tick, r.unit) for r in report.executed] == [(t, u) for t, _, _, u, _, _ in table.rows()]
    assert report.simulation is None and report.plant_note == ""


def test_the_identity_comes_from_the_fpga_and_its_interval_is_enforced_before_the_fifo():
    session = FakeSession(DeviceConfig(device_id=5, units_per_actuator=8, min_interval_ticks=45))
    target = NiFpgaTarget(session)
    identity = target.identify()
    assert (identity.units_per_actuator, identity.min_interval_ticks) == (8, 45)
    from qcontrol import Plant, Timeline

    eight = Plant.thesis().replace(units_per_actuator=8, max_level=8)
    wide = build_table(Timeline(times=[0.0], deltas=[1], plant=eight))  # bounds 0..16 from the timeline
    with pytest.raises(ValueError, match=r"level bounds \[0, 16\] exceed the device's 8 units"):
        target.upload(wide)
    short = build_table(Timeline(times=[0.0, 4e-4], deltas=[1, -1], plant=eight, max_level=8),
                        min_interval_s=None)
    with pytest.raises(ValueError, match=r"not sent to device 5 .*below the device's minimum switching "
                                         r"interval "
                                         r"0.45 ms.*no allocation policy can fix this"):
        target.upload(short)
    assert session.words == [] and "NRows" not in session.values  # nothing written
    fine = build_table(Timeline(times=[0.0, 5e-4], deltas=[1, -1], plant=eight, max_level=8),
                       min_interval_s=None)
    assert target.run(fine).matches_table


def test_unknown_fpga_error_codes_still_give_a_device_error():
    target = NiFpgaTarget(FakeSession())
    with pytest.raises(DeviceRefused, match=r"device refused ODD: UNKNOWN\(99\) \(FPGA error UNKNOWN\(99\)\)"):
        target._command(99, "ODD")


def test_an_aborted_fpga_run_fails_fast():
    table = build_table(pursuit_timeline(), policy="fifo")
    session = FakeSession()
    target = NiFpgaTarget(session)
    target.upload(table)
    target.arm()  # armed but never started: waiting for a run fails at once, not after the timeout
    with pytest.raises(RunAborted, match="device is ARMED"):
        target.wait(timeout_s=5.0)


def test_log_fifo_words_round_trip():
    table = build_table(saccade_timeline())
    for word, (tick, _, a, u, s, lv) in zip(pack_rows_u64(table), table.rows(), strict=True):
        row = unpack_row_u64(word)
        fields = (row.tick, row.actuator, row.unit, row.state, row.level, row.safety)
        assert fields == (tick, a, u, s, lv, False)
    assert unpack_row_u64(1 << 32 | 1 << 16 | 0x80 << 8).safety


def test_a_table_that_does_not_start_all_off_is_not_written():
    """The FPGA upload begins with STOP (all OFF), so only a table from all units OFF can start."""
    from qcontrol import Plant, Timeline

    session = FakeSession()
    target = NiFpgaTarget(session)
    assert target.start_units() == (0, 0)
    step = build_table(Timeline.step(4, 8, plant=Plant.thesis()))
    with pytest.raises(ValueError, match=r"the table starts from level 4 \(units ON 0xf/0x0\) but the device "
                                         r"holds every unit OFF"):
        target.run(step)
    assert session.words == [] and "NRows" not in session.values  # nothing written
