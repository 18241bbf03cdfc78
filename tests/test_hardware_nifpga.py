"""NI-FPGA backend — TESTED AGAINST A FAKE SESSION ONLY (no NI hardware here).

The fake's "FPGA side" rebuilds the protocol's BEGIN / CHUNK / VERIFY from the registers
and the DMA FIFO words and feeds them to the same :class:`Device` rules the emulator uses,
so a wrongly packed FIFO word or header register fails the device's row checks or CRC.
"""

from __future__ import annotations

import struct
import sys

import pytest
from test_export_timelines import pursuit_timeline, saccade_timeline

from qcontrol.export import build_table
from qcontrol.export.table import HEADER_STRUCT
from qcontrol.hardware import Device, DeviceConfig, DeviceRefused, DeviceState
from qcontrol.hardware.nifpga import FpgaNames, NiFpgaTarget, pack_rows_u64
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
        self.fifos = {names.fifo: Fifo(self)}

    def _request(self, kind, payload=b""):
        self.seq += 1
        (reply,) = FrameDecoder().feed(self.device.receive(encode_frame(kind, self.seq, payload)))
        return Nak.unpack(reply.payload).code if reply.type == MsgType.NAK else 0

    def read(self, name):
        d, status = self.device, self.device.status()
        live = {"DeviceID": d.config.device_id, "DeviceTickNs": d.config.tick_ns, "Capacity": d.config.max_rows,
                "State": int(status.state), "RowsReceived": status.rows_received, "Level": status.level,
                "Mask0": status.masks[0], "Mask1": status.masks[1]}
        return live.get(name, self.values.get(name, 0))

    def write(self, name, value):
        self.values[name] = value
        if name != "Command" or value == 0:
            return
        v = self.values
        error = 0
        if value == 1:  # verify: header registers + FIFO words -> BEGIN, CHUNKs, VERIFY
            header = HEADER_STRUCT.pack(v["TickNs"], v["NRows"], v["InitialLevel"], v["MinLevel"],
                                        v["MaxLevel"], 16, v["InitialMask0"], v["InitialMask1"],
                                        v["MinIntervalTicks"])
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
    assert target.upload(table) == table.checksum()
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
