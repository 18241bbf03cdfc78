"""``qcontrol emulate`` (and ``python -m qcontrol.cli.emulate``): the options of the
device emulator, checked by name, and the loop that serves it on a port or a pty.

The emulator itself is :class:`qcontrol.hardware.emulator.Emulator` (no argument parsing).
"""

from __future__ import annotations

import argparse
import math
import queue
import sys
import threading
from collections.abc import Sequence
from typing import TextIO

from qcontrol.cli.support import output_path
from qcontrol.durations import format_tick, parse_interval, parse_tick
from qcontrol.hardware.device import MIN_PAYLOAD, DeviceConfig
from qcontrol.hardware.protocol import MAX_PAYLOAD

__all__ = ["LinePrinter", "add_emulator_arguments", "check_int_option", "device_config_from_args", "main",
           "run_emulator"]


class LinePrinter:
    """The emulator's event lines, printed by a thread of their own: the serve loop never waits
    for stdout (a slow terminal, a pipe nobody reads).

    At most ``limit`` lines wait; beyond that lines are dropped and counted, and the next line
    that fits is preceded by ``(N event line(s) dropped: stdout did not keep up)``.  The
    emulator rate-limits repeated lines itself (:class:`~qcontrol.hardware.emulator.LineLimiter`).

    Examples
    --------
    >>> import io
    >>> from qcontrol.cli.emulate import LinePrinter
    >>> out = io.StringIO()
    >>> printer = LinePrinter(out)
    >>> printer("session 1: all units OFF"); printer.close()
    >>> out.getvalue()
    'session 1: all units OFF\\n'
    """

    def __init__(self, stream: TextIO | None = None, limit: int = 1000) -> None:
        self._stream = stream
        self._lines: queue.Queue[str | None] = queue.Queue(maxsize=limit)
        self.dropped = 0
        self._said_dropped = 0
        self._thread = threading.Thread(target=self._run, name="qcontrol-emulator-lines", daemon=True)
        self._thread.start()

    def __call__(self, text: str) -> None:
        """Queue ``text`` (never blocks; dropped and counted when the queue is full)."""
        try:
            if self.dropped > self._said_dropped:
                missed = self.dropped - self._said_dropped
                self._lines.put_nowait(f"({missed} event line(s) dropped: stdout did not keep up)")
                self._said_dropped = self.dropped
            self._lines.put_nowait(text)
        except queue.Full:
            self.dropped += 1

    def _run(self) -> None:
        while (text := self._lines.get()) is not None:
            print(text, file=self._stream or sys.stdout, flush=True)

    def close(self, timeout_s: float = 2.0) -> None:
        """Print what is queued (waiting at most ``timeout_s``), then stop the thread.

        Examples
        --------
        >>> import io
        >>> from qcontrol.cli.emulate import LinePrinter
        >>> out = io.StringIO(); printer = LinePrinter(out)
        >>> for i in range(3):
        ...     printer(f"line {i}")
        >>> printer.close(); out.getvalue().splitlines()
        ['line 0', 'line 1', 'line 2']
        """
        try:
            self._lines.put(None, timeout=timeout_s)
        except queue.Full:
            return
        self._thread.join(timeout_s)


def add_emulator_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``qcontrol emulate`` / ``python -m qcontrol.cli.emulate``.

    Examples
    --------
    >>> import argparse
    >>> from qcontrol.cli.emulate import add_emulator_arguments
    >>> p = argparse.ArgumentParser(); add_emulator_arguments(p)
    >>> p.parse_args(["--port", "pty", "--device-id", "7"]).device_id
    7
    """
    p.add_argument("--port", required=True,
                   help="serial device path, pyserial URL, or 'pty' to create a pseudo-terminal")
    p.add_argument("--baud", type=int, default=115200, help="baud rate of a real serial port")
    p.add_argument("--device-id", type=int, default=1, help="device id reported by IDENTIFY (0..2^32-1)")
    p.add_argument("--capacity", type=int, default=4096, help="maximum table rows (0..2^32-1)")
    p.add_argument("--max-payload", type=int, default=DeviceConfig().max_payload,
                   help=f"largest request payload the device accepts (bytes, {MIN_PAYLOAD}..{MAX_PAYLOAD})")
    p.add_argument("--tick", default="10us",
                   help="device tick, a whole number of nanoseconds (default 10us = 100 kHz)")
    p.add_argument("--min-interval", default="0.9ms",
                   help="per-unit minimum switching interval, rounded up to whole ticks (0 disables)")
    p.add_argument("--plant", help="plant YAML/JSON to simulate on when the host sends none "
                                   "(default: thesis 2nd order, levels -16..16)")
    p.add_argument("--speed", type=float, default=math.inf,
                   help="simulated seconds per wall second while running (default: inf, at once)")
    p.add_argument("--watchdog", default="2",
                   help="seconds without a valid frame while busy (upload, run, or any unit ON) before all "
                        "units go OFF (default 2; 'off' disables it)")
    p.add_argument("--trigger-after", type=float,
                   help="the emulated hardware trigger input fires this many seconds after a table starts "
                        "waiting for it (default: never; a software TRIGGER still works)")
    p.add_argument("--report", help="write the run reports (executed transitions, response) to this JSON")
    p.add_argument("--max-seconds", type=float, help="exit after this many seconds")


def check_int_option(name: str, value: int, low: int, high: int) -> None:
    """Refuse (``ValueError`` naming the option) an integer option outside ``[low, high]``.

    Examples
    --------
    >>> from qcontrol.cli.emulate import check_int_option
    >>> check_int_option("--capacity", -1, 0, 2**32 - 1)
    Traceback (most recent call last):
    ...
    ValueError: --capacity=-1 must be an integer in [0, 4294967295]
    """
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ValueError(f"{name}={value!r} must be an integer in [{low}, {high}]")


def _seconds_option(name: str, value: float | None, *, zero: bool = False) -> None:
    if value is not None and not (math.isfinite(value) and (value >= 0 if zero else value > 0)):
        raise ValueError(f"{name}={value!r} must be a number of seconds {'>= 0' if zero else '> 0'}, finite")


def device_config_from_args(args: argparse.Namespace) -> tuple[DeviceConfig, str]:
    """The :class:`DeviceConfig` of ``qcontrol emulate``'s options, and a line describing it.

    Every option is checked and named in errors; the tick must be a whole number of
    nanoseconds (the protocol carries ``tick_ns``), never rounded; the minimum interval is
    rounded *up* to whole ticks (the safe side), and the line says so when it was.

    Examples
    --------
    >>> import argparse
    >>> from qcontrol.cli.emulate import add_emulator_arguments, device_config_from_args
    >>> p = argparse.ArgumentParser(); add_emulator_arguments(p)
    >>> print(device_config_from_args(p.parse_args(["--port", "pty", "--tick", "7us"]))[1])
    device: tick 7us, minimum interval 0.903 ms (129 ticks; --min-interval 0.9ms rounded up to whole
    ticks), capacity 4096 rows, max payload 244 bytes
    >>> device_config_from_args(p.parse_args(["--port", "pty", "--tick", "1.5ns"]))
    Traceback (most recent call last):
    ...
    ValueError: --tick='1.5ns' must be a whole number of nanoseconds in [1, 4294967295] (it is 1.5 ns)
    """
    check_int_option("--baud", args.baud, 1, 2**31 - 1)
    check_int_option("--device-id", args.device_id, 0, 2**32 - 1)
    check_int_option("--capacity", args.capacity, 0, 2**32 - 1)
    check_int_option("--max-payload", args.max_payload, MIN_PAYLOAD, MAX_PAYLOAD)
    exact_ns = parse_tick(args.tick, name="--tick") * 1e9
    tick_ns = round(exact_ns)
    if abs(exact_ns - tick_ns) > 1e-6 * max(1.0, exact_ns) or not 1 <= tick_ns <= 2**32 - 1:
        raise ValueError(f"--tick={args.tick!r} must be a whole number of nanoseconds in [1, {2**32 - 1}] "
                         f"(it is {exact_ns:.6g} ns)")
    interval = parse_interval(args.min_interval, name="--min-interval")
    exact_ticks = interval / (tick_ns * 1e-9)
    min_ticks = math.ceil(exact_ticks - 1e-9) if interval else 0
    check_int_option("--min-interval (in device ticks)", min_ticks, 0, 2**32 - 1)
    config = DeviceConfig(device_id=args.device_id, max_rows=args.capacity, tick_ns=tick_ns,
                          min_interval_ticks=min_ticks, max_payload=args.max_payload)
    rounded = (f"; --min-interval {args.min_interval} rounded up to whole ticks"
               if abs(exact_ticks - min_ticks) > 1e-9 * max(1.0, exact_ticks) else "")
    line = (f"device: tick {format_tick(tick_ns * 1e-9)}, minimum interval "
            f"{min_ticks * tick_ns * 1e-6:.6g} ms ({min_ticks} ticks{rounded}), capacity {args.capacity} rows, "
            f"max payload {args.max_payload} bytes")
    return config, line


def _watchdog_option(text: str) -> float | None:
    if str(text).strip().lower() in ("off", "none"):
        return None
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"--watchdog={text!r} must be a number of seconds > 0, or 'off'") from None
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"--watchdog={text!r} must be a positive, finite number of seconds, or 'off'")
    return value


def run_emulator(args: argparse.Namespace) -> int:
    """Build the emulator the options describe and serve until the link ends.

    Every option is checked first (``ValueError`` naming it; see :func:`device_config_from_args`).

    Examples
    --------
    >>> import argparse
    >>> from qcontrol.cli.emulate import add_emulator_arguments, run_emulator
    >>> p = argparse.ArgumentParser(); add_emulator_arguments(p)
    >>> run_emulator(p.parse_args(["--port", "loop://", "--max-seconds", "0.05"]))  # doctest: +ELLIPSIS
    qcontrol emulator (device id 1) serving loop://
    device: tick 10us, ...
    0
    """
    from qcontrol.hardware.emulator import Emulator, serve_pty  # the simulation (numpy)
    from qcontrol.hardware.ports import open_port
    from qcontrol.scenario import load_plant

    config, described = device_config_from_args(args)
    watchdog = _watchdog_option(args.watchdog)
    if not args.speed > 0:  # nan too; inf is allowed (at once)
        raise ValueError(f"--speed={args.speed!r} must be > 0 simulated seconds per wall second (inf: at once)")
    _seconds_option("--trigger-after", args.trigger_after, zero=True)
    _seconds_option("--max-seconds", args.max_seconds)
    plant = load_plant(args.plant) if args.plant else None
    if args.report:  # checked at start-up, not at the first completed run
        output_path(args.report, "--report")
    printer = LinePrinter()
    emulator = Emulator(config, plant=plant, speed=args.speed, report_path=args.report,
                        trigger_after_s=args.trigger_after, on_message=printer)
    described += f", watchdog {watchdog:g} s" if watchdog is not None else ", watchdog off"
    try:
        if args.port == "pty":  # the first line names the port (its last word is the path)
            why = serve_pty(emulator, watchdog, args.max_seconds, described)
        else:
            port = open_port(args.port, baudrate=args.baud, timeout=0.01)
            print(f"qcontrol emulator (device id {args.device_id}) serving {args.port}", flush=True)
            print(described, flush=True)
            try:
                why = emulator.serve(port, watchdog_s=watchdog, max_seconds=args.max_seconds)
            finally:
                port.close()
    finally:
        emulator.wait_for_reports(5.0)  # the last run's "reported" line, then every line queued
        printer.close()
    print(f"emulator stopped: {why}; {emulator.device.runs} run(s)", file=sys.stderr, flush=True)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m qcontrol.cli.emulate --port PATH|pty ...`` (the same as ``qcontrol
    emulate``); returns the exit status.

    Examples
    --------
    >>> from qcontrol.cli.emulate import main
    >>> main(["--port", "loop://", "--max-seconds", "0.05"])
    qcontrol emulator (device id 1) serving loop://
    device: tick 10us, minimum interval 0.9 ms (90 ticks), capacity 4096 rows, max payload 244 bytes,
    watchdog 2 s
    0
    >>> main(["--port", "loop://", "--watchdog", "nan"])
    2
    """
    parser = argparse.ArgumentParser(prog="python -m qcontrol.cli.emulate",
                                     description="Emulated PZT driver speaking the qcontrol protocol.")
    add_emulator_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return run_emulator(args)
    except (ValueError, OSError) as error:
        print(f"qcontrol emulate: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
