"""Upload throughput and request latency to the emulator over a pseudo-terminal.

Runs the emulator in a separate process (``python -m qcontrol.hardware.emulator --port
pty``), the adapter over pyserial on the pty's path, and — side by side on an identical
pty — a peer: a raw echo process with no protocol, driven with the same frame sizes in
the same stop-and-wait pattern.  Prints medians and the protocol/raw ratios.

    python benchmarks/bench_hardware.py [--rows 3000] [--repeat 5] [--pings 300] [--quantization]

``--quantization`` first prints the residual vibration added by tick quantization (10 µs,
2.5 µs, 1 ms) for the designed ``qc.saccade`` (0 -> 4, 2nd order) and ``qc.pursuit``
(20-pulse ramp, 3rd order) commands.

A pty has no baud rate, so these figures measure the software path (framing, CRC,
device checks, Python on both ends); the last line converts the wire bytes of one upload
into the time a real 115200 baud UART would need.
"""

from __future__ import annotations

import argparse
import os
import select
import statistics
import subprocess
import sys
import time
import tty

import qcontrol as qc
from qcontrol.export import build_table
from qcontrol.hardware import Adapter
from qcontrol.hardware.protocol import MsgType, encode_frame

ECHO = r"""
import os, sys, select, tty
master, slave = os.openpty(); tty.setraw(slave)
print(os.ttyname(slave), flush=True); os.close(slave)
while True:
    select.select([master], [], [])
    try:
        data = os.read(master, 4096)
    except OSError:
        continue
    os.write(master, data)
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


def _raw_exchange(fd: int, frame: bytes) -> None:
    os.write(fd, frame)
    got = b""
    while len(got) < len(frame):
        select.select([fd], [], [], 5)
        got += os.read(fd, 4096)


def quantization_costs() -> None:
    """Residual vibration added by snapping the designed commands to 10 us / 2.5 us / 1 ms."""
    import importlib.util

    from qcontrol.export import quantization_report

    cases = []
    if importlib.util.find_spec("qcontrol.synth.saccade") is not None:
        from qcontrol.synth.saccade import saccade

        cases.append(("qc.saccade 0->4 (2nd order)", saccade(qc.Plant.thesis(), start_level=0, target_level=4),
                      qc.Plant.thesis()))
    else:
        print("qcontrol.synth.saccade is not installed: saccade row skipped")
    from qcontrol.synth.pursuit import pursuit

    p3 = qc.Plant.thesis(order=3)
    profile = qc.profiles.Profile.named("ramp", duration=0.36, amplitude=1, units="levels",
                                        degrees_per_level=p3.degrees_per_level)
    cases.append(("qc.pursuit ramp 0->1, 20 pulses (3rd order)",
                  pursuit(p3, profile, duration=0.36, start_level=0, target_level=1, pulses=20), p3))
    for name, timeline, plant in cases:
        for tick in ("10us", "2.5us", "1ms"):
            try:
                r = quantization_report(timeline, tick, plant=plant)
            except ValueError as error:
                print(f"{name} @ {tick}: refused: {error}")
                continue
            print(f"{name} @ {tick}: max shift {r.max_shift_s * 1e6:.2f} us, "
                  f"residual {r.residual_exact:.2e} -> "
                  f"{r.residual_quantized:.2e} levels (added {r.residual_added:+.2e} = "
                  f"{r.residual_added:.4%} of a level), settling {r.settling_exact_s * 1e3:.3f} -> "
                  f"{r.settling_quantized_s * 1e3:.3f} ms")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=3000)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--pings", type=int, default=300)
    parser.add_argument("--quantization", action="store_true", help="print the tick quantization costs first")
    args = parser.parse_args(argv)
    if args.quantization:
        quantization_costs()
    table = _table(args.rows)
    emulator, emu_path = _spawn([sys.executable, "-m", "qcontrol.hardware.emulator", "--port", "pty",
                                 "--capacity", str(max(args.rows, 4096))])
    echo, echo_path = _spawn([sys.executable, "-c", ECHO])
    try:
        uploads = []
        with Adapter.open(emu_path, timeout=2.0) as host:
            host.identify()
            for _ in range(args.repeat):
                host.stop()
                uploads.append(host.upload(table))
            latencies = []
            host_status = host.status()
            for _ in range(args.pings):
                started = time.perf_counter()
                host.status()
                latencies.append(time.perf_counter() - started)
        seconds = statistics.median(u.seconds for u in uploads)
        wire = uploads[0].bytes_sent
        status_frame = len(encode_frame(MsgType.STATUS, 1))
        reply_frame = len(encode_frame(MsgType.STATUS | 0x80, 1, host_status.pack()))

        # peer: the same byte pattern, echoed raw through an identical pty
        fd = os.open(echo_path, os.O_RDWR | os.O_NOCTTY)
        tty.setraw(fd)
        chunk = encode_frame(MsgType.CHUNK, 1, table.row_bytes(0, 30) + b"\0\0\0\0")
        raw_times = []
        for _ in range(args.repeat):
            started = time.perf_counter()
            for _ in range(uploads[0].frames):
                _raw_exchange(fd, chunk)
            raw_times.append(time.perf_counter() - started)
        raw_lat = []
        ping = encode_frame(MsgType.STATUS, 1)
        for _ in range(args.pings):
            started = time.perf_counter()
            _raw_exchange(fd, ping)
            raw_lat.append(time.perf_counter() - started)
        os.close(fd)
    finally:
        for proc in (emulator, echo):
            proc.terminate()
            proc.wait(timeout=10)
    raw_seconds = statistics.median(raw_times)
    lat = statistics.median(latencies)
    raw = statistics.median(raw_lat)
    print(f"table: {table.n_rows} rows, {uploads[0].frames} frames, {wire} bytes on the wire "
          f"({8 * table.n_rows / wire:.0%} row payload)")
    print(f"upload to emulator over pty: median {seconds * 1e3:.1f} ms -> {wire / seconds:,.0f} bytes/s, "
          f"{table.n_rows / seconds:,.0f} rows/s (repeat {args.repeat})")
    print(f"peer (raw echo, same frames, stop-and-wait): median {raw_seconds * 1e3:.1f} ms; "
          f"protocol/raw time ratio {seconds / raw_seconds:.2f}")
    print(f"request latency (STATUS round trip, {status_frame}-byte request): median {lat * 1e6:.0f} us; "
          f"raw echo {raw * 1e6:.0f} us; ratio {lat / raw:.2f} (n={args.pings})")
    print(f"at 115200 baud (10 bits/byte) the same upload needs >= {wire * 10 / 115200 * 1e3:.0f} ms "
          f"({table.n_rows / (wire * 10 / 115200):,.0f} rows/s), request+reply latency >= "
          f"{(status_frame + reply_frame) * 10 / 115200 * 1e6:.0f} us")
    return 0


if __name__ == "__main__":
    sys.exit(main())
