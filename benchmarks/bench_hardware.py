"""Upload throughput and request latency to the emulator over a pseudo-terminal.

Runs the emulator in a separate process (``python -m qcontrol.hardware.emulator --port
pty``), the adapter over pyserial on the pty's path, and — side by side, interleaved, on
an identical pty — a peer: a process with no protocol that answers every frame it receives
with a reply of the *same length* as the real protocol reply to that frame (a CHUNK gets
12 bytes, a STATUS 43, ...).  The host side of the peer replays the exact frames the
adapter sent, in the same stop-and-wait pattern.  So the protocol/peer ratio is the cost
of the protocol's work (COBS, CRCs, row checks, state machine, Python on both ends), not of
byte counts.  The peer blocks in ``select`` (it keeps its pty slave open, so it never
spins on a hang-up) and uses no CPU while idle.

    python benchmarks/bench_hardware.py [--rows 3000] [--repeat 21] [--pings 400] [--quantization]

``--quantization`` first prints the residual vibration added by tick quantization (10 µs,
2.5 µs, 1 ms) for the designed ``qc.saccade`` (0 -> 4, 2nd order) and ``qc.pursuit``
(20-pulse ramp, 3rd order) commands.

A pty has no baud rate, so these figures measure the software path; the last line
converts the wire bytes of one upload into the time a real 115200 baud UART would need.
"""

from __future__ import annotations

import argparse
import json
import os
import select
import statistics
import subprocess
import sys
import time
import tty

import qcontrol as qc
from qcontrol.export import build_table
from qcontrol.hardware import Adapter, FaultyPort
from qcontrol.hardware.protocol import DeviceState, FrameDecoder, MsgType, Status, encode_frame

# the peer: answers each frame with as many bytes as the protocol's reply to its type
PEER = r"""
import json, os, select, sys, tty
sizes = {int(k): v for k, v in json.loads(sys.argv[1]).items()}
master, slave = os.openpty(); tty.setraw(slave)
print(os.ttyname(slave), flush=True)   # the slave stays open here: no hang-up, no busy loop
pending = b""
while True:
    select.select([master], [], [])
    pending += os.read(master, 65536)
    while b"\x00" in pending:
        frame, pending = pending.split(b"\x00", 1)
        if frame:
            n = sizes.get(frame[2] if len(frame) > 2 else 0, 12)
            os.write(master, b"\x01" * (n - 1) + b"\x00")
"""


def _spawn(argv: list[str]) -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    ready, _, _ = select.select([proc.stdout], [], [], 60)
    if not ready:
        proc.kill()
        raise SystemExit("process did not start")
    return proc, proc.stdout.readline().decode().split()[-1]


def _table(rows: int):
    # a pulse train at 1 ms spacing: every event toggles one unit (fifo spreads them)
    times = [i * 1e-3 for i in range(rows)]
    deltas = [1 if i % 2 == 0 else -1 for i in range(rows)]
    return build_table(qc.Timeline(times=times, deltas=deltas), policy="fifo")


def _exchange(fd: int, frame: bytes) -> None:
    """Write one frame and read until the end of its reply (stop-and-wait)."""
    os.write(fd, frame)
    got = b""
    while not got.endswith(b"\x00"):
        select.select([fd], [], [], 5)
        got += os.read(fd, 4096)


def quantization_costs() -> None:
    """Residual vibration added by snapping the designed commands to 10 us / 2.5 us / 1 ms."""
    from qcontrol.export import quantization_report

    p2, p3 = qc.Plant.thesis(), qc.Plant.thesis(order=3)
    profile = qc.profiles.Profile.named("ramp", duration=0.36, amplitude=1, units="levels",
                                        degrees_per_level=p3.degrees_per_level)
    cases = [("qc.saccade 0->4 (2nd order)", qc.saccade(p2, start_level=0, target_level=4), p2),
             ("qc.pursuit ramp 0->1, 20 pulses (3rd order)",
              qc.pursuit(p3, profile, duration_s=0.36, start_level=0, target_level=1, pulses=20), p3)]
    for name, timeline, plant in cases:
        for tick in ("10us", "2.5us", "1ms"):
            try:
                r = quantization_report(timeline, tick, plant=plant)
            except ValueError as error:
                print(f"{name} @ {tick}: refused: {error}")
                continue
            print(f"{name} @ {tick}: max shift {r.max_shift_s * 1e6:.2f} us, "
                  f"residual {r.residual_exact:.2e} -> {r.residual_quantized:.2e} levels (difference envelope "
                  f"{r.residual_difference:.2e} = {r.residual_difference:.4%} of a level), settling "
                  f"{r.settling_exact_s * 1e3:.3f} -> {r.settling_quantized_s * 1e3:.3f} ms")


def _spread(values: list[float]) -> str:
    q = statistics.quantiles(values, n=4)
    return f"IQR {q[0] * 1e3:.2f}..{q[2] * 1e3:.2f} ms"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=3000)
    parser.add_argument("--repeat", type=int, default=21)
    parser.add_argument("--pings", type=int, default=400)
    parser.add_argument("--quantization", action="store_true", help="print the tick quantization costs first")
    args = parser.parse_args(argv)
    if args.quantization:
        quantization_costs()
    table = _table(args.rows)
    idle = Status(DeviceState.IDLE, 0, 0, 0, 0, (0, 0), 0, 0, 0, 0)
    status_reply = len(encode_frame(MsgType.STATUS | 0x80, 1, idle.pack()))
    sizes = {int(MsgType.BEGIN): len(encode_frame(0x82, 1)),
             int(MsgType.CHUNK): len(encode_frame(0x83, 1, bytes(4))),
             int(MsgType.VERIFY): len(encode_frame(0x84, 1, bytes(4))),
             int(MsgType.STATUS): status_reply}
    emulator, emu_path = _spawn([sys.executable, "-m", "qcontrol.hardware.emulator", "--port", "pty",
                                 "--capacity", str(max(args.rows, 4096))])
    peer, peer_path = _spawn([sys.executable, "-c", PEER, json.dumps(sizes)])
    fd = os.open(peer_path, os.O_RDWR | os.O_NOCTTY)
    tty.setraw(fd)
    try:
        with Adapter.open(emu_path, timeout=2.0) as host:
            host.identify()
            frames: list[bytes] = []

            def record(_: int, frame: bytes) -> str:
                # the timed upload is BEGIN .. VERIFY: the STATUS before it (which units the
                # device holds) is not part of UploadResult.seconds, so the peer skips it too
                if FrameDecoder().feed(frame)[0].type != MsgType.STATUS:
                    frames.append(frame)
                return "pass"

            recorder = FaultyPort(host.port, record)
            host.port = recorder
            first = host.upload(table)
            host.port = recorder.port
            uploads, raw_times = [], []
            for _ in range(args.repeat):  # interleaved: protocol upload, then the peer's
                host.stop()
                uploads.append(host.upload(table))
                started = time.perf_counter()
                for frame in frames:
                    _exchange(fd, frame)
                raw_times.append(time.perf_counter() - started)
            latencies, raw_lat = [], []
            ping = encode_frame(MsgType.STATUS, 1)
            for _ in range(args.pings):
                started = time.perf_counter()
                host.status()
                latencies.append(time.perf_counter() - started)
                started = time.perf_counter()
                _exchange(fd, ping)
                raw_lat.append(time.perf_counter() - started)
    finally:
        os.close(fd)
        for proc in (emulator, peer):
            proc.terminate()
            proc.wait(timeout=10)
    seconds = [u.seconds for u in uploads]
    wire = first.bytes_sent
    median, raw_median = statistics.median(seconds), statistics.median(raw_times)
    ratios = [a / b for a, b in zip(seconds, raw_times, strict=True)]
    lat, raw = statistics.median(latencies), statistics.median(raw_lat)
    print(f"table: {table.n_rows} rows, {first.frames} frames, {wire} bytes on the wire "
          f"({8 * table.n_rows / wire:.0%} row payload)")
    print(f"upload to emulator over pty: median {median * 1e3:.1f} ms ({_spread(seconds)}) -> "
          f"{wire / median:,.0f} bytes/s, {table.n_rows / median:,.0f} rows/s (repeat {args.repeat})")
    print(f"peer (no protocol, same frames, same reply sizes, stop-and-wait): median {raw_median * 1e3:.1f} ms "
          f"({_spread(raw_times)}); protocol/peer time ratio {median / raw_median:.2f} (median of paired "
          f"ratios {statistics.median(ratios):.2f}, IQR {statistics.quantiles(ratios, n=4)[0]:.2f}.."
          f"{statistics.quantiles(ratios, n=4)[2]:.2f})")
    print(f"request latency (STATUS round trip, {len(ping)}-byte request, {status_reply}-byte reply): median "
          f"{lat * 1e6:.0f} us; peer {raw * 1e6:.0f} us; ratio {lat / raw:.2f} (n={args.pings})")
    print(f"at 115200 baud (10 bits/byte) the same upload needs >= {wire * 10 / 115200 * 1e3:.0f} ms "
          f"({table.n_rows / (wire * 10 / 115200):,.0f} rows/s), request+reply latency >= "
          f"{(len(ping) + status_reply) * 10 / 115200 * 1e6:.0f} us")
    return 0


if __name__ == "__main__":
    sys.exit(main())
