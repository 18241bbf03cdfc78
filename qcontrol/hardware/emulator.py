"""Device emulator: the firmware state machine on a serial port, against the plant model.

:class:`Emulator` wraps a :class:`~qcontrol.hardware.device.Device` and, after every
run, turns the *executed* transitions back into a command and simulates the plant's
response to it (exact closed form, :mod:`qcontrol.simulate`), reporting the executed
per-unit transitions and the simulated response.  Execution is in simulated time: by
default a started table runs to its end at once (``speed=inf``); a finite ``speed``
(simulated seconds per wall second) makes a run take wall time, so STOP and link loss can
interrupt it.

The report is served over the protocol as READ resource 1 (JSON), and kept in
:attr:`Emulator.reports` (``--report FILE`` writes them).

Run it on a port::

    python -m qcontrol.hardware.emulator --port pty          # makes a pty, prints its path
    qcontrol emulate --port /dev/ttyUSB0                     # or a device path / pyserial URL

Link loss: a hang-up of the port (read error, end of file) switches every unit OFF; so
does the watchdog, when no valid frame arrives for ``watchdog_s`` while an upload or a run
is in progress.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from qcontrol import metrics
from qcontrol.hardware.device import Device, DeviceConfig
from qcontrol.hardware.ports import FdPort, Port, open_port
from qcontrol.hardware.protocol import DeviceState
from qcontrol.plant import Plant
from qcontrol.simulate import Response, residual
from qcontrol.timeline import Timeline

__all__ = ["RESOURCE_SIMULATION", "Emulator", "main", "simulate_executed"]

RESOURCE_SIMULATION = 1
REPORT_FORMAT = "qcontrol.emulator_report/1"


def simulate_executed(plant: Plant, rows: Sequence[Any], *, tick_s: float, initial_level: int,
                      band: float = 0.02, sample_period_s: float = 1e-3) -> dict[str, Any]:
    """Simulated response to executed transitions (``tick, actuator, unit, state, level``).

    The plant is chosen for the move explicitly (``plant.for_move``); the response is
    the exact closed form from rest at ``initial_level``.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.hardware.emulator import simulate_executed
    >>> rows = [(0, 0, 1, 1, 1), (0, 0, 2, 1, 2)]
    >>> r = simulate_executed(qc.Plant.thesis(), rows, tick_s=1e-5, initial_level=0)
    >>> r["final_level"], round(r["final_angle_deg"], 4), round(r["overshoot"], 3)
    (2, 1.2814, 0.544)
    """
    times: list[float] = []
    deltas: list[int] = []
    level = initial_level
    for tick, _, _, _, after in rows:
        t = tick * tick_s
        if times and times[-1] == t:
            deltas[-1] += after - level
        else:
            times.append(t)
            deltas.append(after - level)
        level = after
    keep = [i for i, d in enumerate(deltas) if d]
    lo = min([initial_level, *[r[4] for r in rows]])
    hi = max([initial_level, *[r[4] for r in rows]])
    command = Timeline(times=[times[i] for i in keep], deltas=[deltas[i] for i in keep],
                       initial_level=initial_level, min_level=lo, max_level=hi)
    model = plant.for_move(initial_level, command.final_level)
    res = residual(model, command)
    moved = command.final_level != initial_level
    settle = metrics.settling_time(model, command, band) if moved else math.nan
    quiet = metrics.quiet_time(model, command, 0.01) if command.n_events else 0.0
    t = np.arange(0.0, max(quiet, command.end_time) + 0.05, sample_period_s)
    angle = Response(model, command).angle(t)
    return {
        "plant": model.describe(),
        "initial_level": initial_level,
        "final_level": command.final_level,
        "n_transitions": len(rows),
        "end_time_s": command.end_time,
        "final_angle_deg": float(model.angle_of_level(command.final_level)),
        "peak_angle_deg": float(angle.max()) if angle.size else 0.0,
        "overshoot": metrics.overshoot(model, command) if moved else math.nan,
        "residual_levels": res.amplitude,
        "settling_time_s": settle,
        "samples": {"period_s": sample_period_s, "angle_deg": [round(float(a), 9) for a in angle]},
    }


class Emulator:
    """The device state machine plus the plant model: what ``qcontrol emulate`` runs.

    Parameters
    ----------
    config : DeviceConfig, optional
        Identity and limits of the emulated driver.
    plant : Plant, optional
        Model the executed command is simulated on (default: the thesis's 2nd-order
        model with both actuators, levels -16..16).
    speed : float
        Simulated seconds per wall second while a table runs (``inf``: at once).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.export import build_table
    >>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort
    >>> emulator = Emulator()
    >>> with Adapter(LoopbackPort(emulator)) as host:
    ...     report = host.run(build_table(qc.Timeline(times=[0.0, 0.012], deltas=[3, 1])))
    >>> report.matches_table, emulator.reports[-1]["final_level"]
    (True, 4)
    """

    def __init__(self, config: DeviceConfig | None = None, *, plant: Plant | None = None,
                 speed: float = math.inf, report_path: str | Path | None = None) -> None:
        if not speed > 0:
            raise ValueError(f"{speed=} must be > 0 (simulated seconds per wall second; inf = at once)")
        self.config = config or DeviceConfig()
        self.plant = plant or Plant.thesis(pair=True)
        self.speed = float(speed)
        self.report_path = Path(report_path) if report_path else None
        self.reports: list[dict[str, Any]] = []
        self.device = Device(self.config, resources={RESOURCE_SIMULATION: self._report_bytes},
                             on_run_complete=self._completed)
        self._run_started_wall: float | None = None

    # ------------------------------------------------------------------ device hooks
    def _completed(self, device: Device) -> None:
        rows = [(r.tick, r.actuator, r.unit, r.state, r.level) for r in device.executed_rows()]
        report = simulate_executed(self.plant, rows, tick_s=self.config.tick_ns * 1e-9,
                                   initial_level=device.run_initial_level)
        report = {"format": REPORT_FORMAT, "device_id": self.config.device_id, "run": device.runs,
                  "tick_s": self.config.tick_ns * 1e-9, "transitions": [list(r) for r in rows], **report}
        self.reports.append(report)
        if self.report_path is not None:
            self.report_path.write_text(json.dumps(self.reports, indent=1), encoding="utf-8")

    def _report_bytes(self) -> bytes:
        if not self.reports:
            return b""
        summary = {k: v for k, v in self.reports[-1].items() if k not in ("samples", "transitions")}
        return json.dumps(summary).encode("utf-8")

    # ------------------------------------------------------------------ feeding
    def feed(self, data: bytes) -> bytes:
        """Bytes in from the host -> reply bytes (and execution in simulated time)."""
        before = self.device.state
        reply = self.device.receive(data)
        if self.device.state == DeviceState.RUNNING and before != DeviceState.RUNNING:
            self._run_started_wall = time.monotonic()
        self.tick()
        return reply

    def tick(self) -> None:
        """Advance a running table: to its end (``speed=inf``) or by the elapsed wall time."""
        device = self.device
        if device.state != DeviceState.RUNNING:
            return
        if math.isinf(self.speed):
            device.run_to_end()
            return
        if self._run_started_wall is None:
            self._run_started_wall = time.monotonic()
        elapsed = (time.monotonic() - self._run_started_wall) * self.speed
        target = int(elapsed / (self.config.tick_ns * 1e-9))
        device.advance(max(0, target - device.clock))

    # ------------------------------------------------------------------ I/O loop
    def serve(self, port: Port, *, watchdog_s: float | None = 2.0, reconnect: bool = False,
              max_seconds: float | None = None) -> str:
        """Serve the protocol on ``port`` until hang-up (or ``max_seconds``); returns why.

        With ``reconnect`` (a pty the emulator owns) a hang-up switches all units OFF
        and the loop waits for the host to come back.
        """
        last_frame = time.monotonic()
        started = last_frame
        handled = self.device.frames_handled
        connected = False
        while max_seconds is None or time.monotonic() - started < max_seconds:
            try:
                data = port.read(port.in_waiting or 1)
            except OSError as error:
                if connected or self.device.state != DeviceState.IDLE:
                    self.device.link_lost()
                connected = False
                if not reconnect:
                    return f"link lost: {error}"
                time.sleep(0.01)
                continue
            now = time.monotonic()
            if data:
                connected = True
                reply = self.feed(data)
                if reply:
                    port.write(reply)
                if self.device.frames_handled != handled:
                    handled = self.device.frames_handled
                    last_frame = now
            else:
                self.tick()
            busy = self.device.state not in (DeviceState.IDLE, DeviceState.DONE)
            if watchdog_s is not None and busy and now - last_frame > watchdog_s:
                self.device.link_lost()
        return "time limit"


def _serve_pty(emulator: Emulator, watchdog_s: float | None, max_seconds: float | None) -> str:
    import tty  # POSIX only

    master, slave = os.openpty()
    tty.setraw(slave)
    path = os.ttyname(slave)
    os.close(slave)  # the host's open() makes the pty live; its close() is a hang-up
    print(f"qcontrol emulator (device id {emulator.config.device_id}) listening on {path}", flush=True)
    port = FdPort(master, timeout=0.01)
    try:
        return emulator.serve(port, watchdog_s=watchdog_s, reconnect=True, max_seconds=max_seconds)
    finally:
        port.close()


def add_emulator_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``qcontrol emulate`` / ``python -m qcontrol.hardware.emulator``.

    Examples
    --------
    >>> import argparse
    >>> from qcontrol.hardware.emulator import add_emulator_arguments
    >>> p = argparse.ArgumentParser(); add_emulator_arguments(p)
    >>> p.parse_args(["--port", "pty", "--device-id", "7"]).device_id
    7
    """
    p.add_argument("--port", required=True,
                   help="serial device path, pyserial URL, or 'pty' to create a pseudo-terminal")
    p.add_argument("--baud", type=int, default=115200, help="baud rate of a real serial port")
    p.add_argument("--device-id", type=int, default=1, help="device id reported by IDENTIFY")
    p.add_argument("--capacity", type=int, default=4096, help="maximum table rows")
    p.add_argument("--tick", default="10us", help="device tick (default 10us = 100 kHz)")
    p.add_argument("--min-interval", default="0.9ms", help="per-unit minimum switching interval")
    p.add_argument("--plant", help="plant YAML/JSON to simulate on (default: thesis 2nd order, -16..16)")
    p.add_argument("--speed", type=float, default=math.inf,
                   help="simulated seconds per wall second while running (default: inf, at once)")
    p.add_argument("--watchdog", type=float, default=2.0,
                   help="seconds without a valid frame during an upload/run before all units go OFF")
    p.add_argument("--report", help="write the run reports (executed transitions, response) to this JSON")
    p.add_argument("--max-seconds", type=float, help="exit after this many seconds")


def run_emulator(args: argparse.Namespace) -> int:
    """Build the emulator the options describe and serve until the link ends."""
    from qcontrol.export.quantize import parse_tick

    tick_ns = round(parse_tick(args.tick) * 1e9)
    min_ticks = math.ceil(parse_tick(args.min_interval) / (tick_ns * 1e-9) - 1e-9) \
        if args.min_interval not in ("0", "none", "off") else 0
    config = DeviceConfig(device_id=args.device_id, max_rows=args.capacity, tick_ns=tick_ns,
                          min_interval_ticks=min_ticks)
    plant = None
    if args.plant:
        from qcontrol.cli import _load_plant  # the CLI's plant-file reader (YAML/JSON)

        plant = _load_plant(args.plant)
    emulator = Emulator(config, plant=plant, speed=args.speed, report_path=args.report)
    if args.port == "pty":
        why = _serve_pty(emulator, args.watchdog, args.max_seconds)
    else:
        port = open_port(args.port, baudrate=args.baud, timeout=0.01)
        print(f"qcontrol emulator (device id {args.device_id}) serving {args.port}", flush=True)
        try:
            why = emulator.serve(port, watchdog_s=args.watchdog, max_seconds=args.max_seconds)
        finally:
            port.close()
    print(f"emulator stopped: {why}; {emulator.device.runs} run(s)", file=sys.stderr, flush=True)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m qcontrol.hardware.emulator --port PATH|pty ...``; returns the exit status.

    Examples
    --------
    >>> from qcontrol.hardware.emulator import main
    >>> main(["--port", "loop://", "--max-seconds", "0.05"])
    qcontrol emulator (device id 1) serving loop://
    0
    """
    parser = argparse.ArgumentParser(prog="python -m qcontrol.hardware.emulator",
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
