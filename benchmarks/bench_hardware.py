"""Upload throughput and request latency to the emulator over a pseudo-terminal.

Runs the emulator in a separate process (``python -m qcontrol.cli.emulate --port
pty``), the adapter over pyserial on the pty's path, and — side by side, interleaved, on
an identical pty — a peer: a process with no protocol that answers every frame it receives
with a reply of the *same length* as the real protocol reply to that frame (a CHUNK gets
12 bytes, a STATUS 43, ...).  The host side of the peer replays the exact frames the
adapter sent, in the same stop-and-wait pattern.  So the protocol/peer ratio is the cost
of the protocol's work (COBS, CRCs, row checks, state machine, Python on both ends), not of
byte counts.  The peer blocks in ``select`` (it keeps its pty slave open, so it never
spins on a hang-up) and uses no CPU while idle.

    python benchmarks/bench_hardware.py [--rows 3000] [--repeat 21] [--pings 400] [--quantization]
                                        [--baud 115200 --baud-rows 4096] [--attack 3]

``--quantization`` first prints the residual vibration added by tick quantization (10 µs,
2.5 µs, 1 ms) for the designed ``qc.saccade`` (0 -> 4, 2nd order) and ``qc.pursuit``
(20-pulse ramp, 3rd order) commands.

A pty has no baud rate, so these figures measure the software path; the last line
converts the wire bytes of one upload into the time a real 115200 baud UART would need.

``--baud B`` also uploads a ``--baud-rows`` table through a *UART relay*: a process between
the adapter's pty and the emulator's that forwards each direction at B baud (10 bits per
byte; a frame is handed on when its last byte has arrived, as a UART receiver does), and
prints the measured upload time next to the payload-only bound (8 bytes per row) and the
stop-and-wait bound (every request and reply byte of the upload, one after the other).

``--attack N`` measures, N times against the emulator process (2 s watchdog): a host ends
a run holding level 4 and floods ``01 00`` for 3 s without reading; how long after the last
valid frame the watchdog switched everything OFF (the emulator's clock, and as the host
saw the line), and how long after the flood a new host's session was open.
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


# a UART relay: forwards between its own pty (printed) and the emulator's pty at BAUD
RELAY = r"""
import os, select, sys, time, tty
baud, target = float(sys.argv[1]), sys.argv[2]
byte_s = 10.0 / baud
master, slave = os.openpty(); tty.setraw(slave)
far = os.open(target, os.O_RDWR | os.O_NOCTTY); tty.setraw(far)
print(os.ttyname(slave), flush=True)
lines = {master: [far, 0.0, []], far: [master, 0.0, []]}   # source -> [sink, line free at, queue]
while True:
    due = [q[0][0] for _, _, q in lines.values() if q]
    timeout = max(0.0, min(due) - time.monotonic()) if due else None
    ready, _, _ = select.select(list(lines), [], [], timeout)
    now = time.monotonic()
    for fd in ready:
        try:
            data = os.read(fd, 4096)
        except OSError:
            data = b""
        if not data:
            continue
        line = lines[fd]
        line[1] = max(line[1], now) + len(data) * byte_s   # the bytes leave at B baud
        line[2].append((line[1], data))
    for line in lines.values():
        while line[2] and line[2][0][0] <= time.monotonic():
            os.write(line[0], line[2].pop(0)[1])
"""


def _spread(values: list[float]) -> str:
    q = statistics.quantiles(values, n=4)
    return f"IQR {q[0] * 1e3:.2f}..{q[2] * 1e3:.2f} ms"


def baud_upload(rows: int, baud: int, repeat: int, window: int = 1) -> None:
    """Upload a ``rows``-row table through the UART relay (``window`` CHUNKs in flight);
    measured vs the two bounds."""
    table = _table(rows)
    emulator, emu_path = _spawn([sys.executable, "-m", "qcontrol.cli.emulate", "--port", "pty",
                                 "--capacity", str(max(rows, 4096))])
    relay, relay_path = _spawn([sys.executable, "-c", RELAY, str(baud), emu_path])
    try:
        with Adapter.open(relay_path, timeout_s=2.0, window=window) as host:
            host.identify()
            sizes: list[int] = []

            def record(_: int, frame: bytes) -> str:
                if FrameDecoder().feed(frame)[0].type != MsgType.STATUS:
                    sizes.append(len(frame))
                return "pass"

            recorder = FaultyPort(host.port, record)
            host.port = recorder
            first = host.upload(table)
            host.port = recorder.port
            times = []
            for _ in range(repeat):
                host.stop()
                times.append(host.upload(table).seconds)
    finally:
        for proc in (relay, emulator):
            proc.terminate()
            proc.wait(timeout=10)
    byte_s = 10 / baud
    replies = len(encode_frame(0x82, 1)) * 1 + len(encode_frame(0x83, 1, bytes(4))) * (first.frames - 2) + \
        len(encode_frame(0x84, 1, bytes(4)))
    saw = (sum(sizes) + replies) * byte_s
    payload = 8 * rows * byte_s
    median = statistics.median(times)
    requests = sum(sizes) * byte_s
    print(f"{rows} rows at {baud} baud through a UART relay, window {window}: upload median {median:.3f} s "
          f"(n={repeat}, {_spread(times)}); requests alone {requests:.3f} s; "
          f"stop-and-wait bound {saw:.3f} s (every request and reply byte, one after the "
          f"other); payload-only bound {payload:.3f} s; measured/stop-and-wait {median / saw:.3f}, "
          f"payload/measured {payload / median:.3f}; resends {first.retransmissions}")


def attack(n: int) -> None:
    """The reply-ignoring flood: watchdog latency after the last valid frame, reconnect time."""
    late_device, late_host, reconnect = [], [], []
    for _ in range(n):
        proc = subprocess.Popen([sys.executable, "-m", "qcontrol.cli.emulate", "--port", "pty"],
                                stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, bufsize=1)
        try:
            path = proc.stdout.readline().split()[-1]
            host = Adapter.open(path, timeout_s=2.0)
            host.run(build_table(qc.Timeline(times=[0.0], deltas=[4])))  # ends holding level 4
            host.status()
            last_valid = time.monotonic()
            fd = host.port.fd
            os.set_blocking(fd, False)
            flood, started = b"\x01\x00" * 2048, time.monotonic()
            seen = None
            while time.monotonic() - started < 3.0:
                try:
                    os.write(fd, flood)
                except BlockingIOError:
                    pass
                if seen is None and select.select([proc.stdout], [], [], 0.001)[0]:
                    line = proc.stdout.readline()
                    if line.startswith("watchdog:"):
                        seen = (time.monotonic(), line)
            while seen is None:
                line = proc.stdout.readline()
                if line.startswith("watchdog:"):
                    seen = (time.monotonic(), line)
            host.close()
            stopped = time.monotonic()
            with Adapter.open(path, timeout_s=2.0) as second:
                second.open_session()
                reconnect.append(time.monotonic() - stopped)
            late_device.append(float(seen[1].split("last one ")[1].split(" s")[0]))
            late_host.append(seen[0] - last_valid)
        finally:
            proc.terminate()
            proc.wait(timeout=10)
    print(f"reply-ignoring flood (01 00 for 3 s, 2 s watchdog, n={n}): units OFF "
          f"{statistics.median(late_device):.3f} s after the last valid frame by the emulator's clock (max "
          f"{max(late_device):.3f} s), {statistics.median(late_host):.3f} s as the host saw the line (max "
          f"{max(late_host):.3f} s); a new host's session open {statistics.median(reconnect) * 1e3:.1f} ms "
          f"after the flood stopped (max {max(reconnect) * 1e3:.1f} ms)")


def upload_vs_peer(rows: int, repeat: int, pings: int):
    """Uploads of a ``rows``-row table to the emulator and the peer, interleaved; STATUS
    round trips to both: ``(table, first, uploads, raw_times, latencies, raw_lat, ping,
    status_reply)``."""
    table = _table(rows)
    idle = Status(DeviceState.IDLE, 0, 0, 0, 0, (0, 0), 0, 0, 0, 0)
    status_reply = len(encode_frame(MsgType.STATUS | 0x80, 1, idle.pack()))
    sizes = {int(MsgType.BEGIN): len(encode_frame(0x82, 1)),
             int(MsgType.CHUNK): len(encode_frame(0x83, 1, bytes(4))),
             int(MsgType.VERIFY): len(encode_frame(0x84, 1, bytes(4))),
             int(MsgType.STATUS): status_reply}
    emulator, emu_path = _spawn([sys.executable, "-m", "qcontrol.cli.emulate", "--port", "pty",
                                 "--capacity", str(max(rows, 4096))])
    peer, peer_path = _spawn([sys.executable, "-c", PEER, json.dumps(sizes)])
    fd = os.open(peer_path, os.O_RDWR | os.O_NOCTTY)
    tty.setraw(fd)
    try:
        with Adapter.open(emu_path, timeout_s=2.0) as host:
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
            for _ in range(repeat):  # interleaved: protocol upload, then the peer's
                host.stop()
                uploads.append(host.upload(table))
                started = time.perf_counter()
                for frame in frames:
                    _exchange(fd, frame)
                raw_times.append(time.perf_counter() - started)
            latencies, raw_lat = [], []
            ping = encode_frame(MsgType.STATUS, 1)
            for _ in range(pings):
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
    return table, first, uploads, raw_times, latencies, raw_lat, ping, status_reply


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=3000)
    parser.add_argument("--repeat", type=int, default=21)
    parser.add_argument("--pings", type=int, default=400)
    parser.add_argument("--quantization", action="store_true", help="print the tick quantization costs first")
    parser.add_argument("--baud", type=int, help="also upload through a UART relay at this baud rate")
    parser.add_argument("--baud-rows", type=int, default=4096, help="rows of the table sent through the relay")
    parser.add_argument("--attack", type=int, default=0, help="measure the reply-ignoring flood N times")
    parser.add_argument("--only", action="store_true", help="only the --baud / --attack measurements")
    args = parser.parse_args(argv)
    if args.quantization:
        quantization_costs()
    if args.baud:
        for window in (1, 4):
            baud_upload(args.baud_rows, args.baud, max(3, args.repeat // 4), window)
    if args.attack:
        attack(args.attack)
    if args.only:
        return 0
    table, first, uploads, raw_times, latencies, raw_lat, ping, status_reply = upload_vs_peer(
        args.rows, args.repeat, args.pings)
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


# the suite's protocol (python -m benchmarks): (case, ours median s, peer median s, note)
def rows(quick: bool) -> list[tuple[str, float, float, str]]:
    n_rows, repeat, pings = (200, 3, 20) if quick else (3000, 11, 200)
    table, first, uploads, raw_times, latencies, raw_lat, _, _ = upload_vs_peer(n_rows, repeat, pings)
    upload = statistics.median(u.seconds for u in uploads)
    return [(f"upload {table.n_rows} rows to the emulator over a pty "
             f"({table.n_rows / upload:,.0f} rows/s)", upload, statistics.median(raw_times),
             f"no-protocol peer: the same {first.frames} frames, same reply sizes, stop-and-wait"),
            ("STATUS round trip", statistics.median(latencies), statistics.median(raw_lat),
             "no-protocol peer, same request and reply sizes")]
