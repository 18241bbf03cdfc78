"""Device emulator: the firmware state machine on a serial port, against the plant model.

:class:`Emulator` wraps a :class:`~qcontrol.hardware.device.Device` and, after every
run, turns the *executed* transitions back into a command and simulates the plant's
response to it (exact closed form, :mod:`qcontrol.simulate`), reporting the executed
per-unit transitions and the simulated response.  Execution is in simulated time: by
default a started table runs to its end at once (``speed=inf``); a finite ``speed``
(simulated seconds per wall second) makes a run take wall time, so STOP and link loss can
interrupt it.

**Which plant.** The host sends the table's plant (WRITE resource
:data:`RESOURCE_PLANT`, JSON of ``Plant.to_dict``) before it runs a table; the emulator
then simulates on exactly the model the command was designed and exported for.  Without
one it uses its own plant (``--plant FILE``, default the thesis's 2nd-order model with
both actuators, levels −16..16) and says so in the report (``plant_source``); when a
host plant replaces an explicit ``--plant`` it prints a note.

The report is served over the protocol as READ resource :data:`RESOURCE_SIMULATION`
(JSON), and kept in :attr:`Emulator.reports` (``--report FILE`` writes them; strict JSON,
``null`` where a figure does not exist, e.g. the settling time of a zero net move).

Run it on a port::

    python -m qcontrol.cli.emulate --port pty                # makes a pty, prints its path
    qcontrol emulate --port /dev/ttyUSB0                     # or a device path / pyserial URL

Link loss: a hang-up of the port (read error, end of file) switches every unit OFF; so
does the watchdog, when no valid frame arrives for ``watchdog_s`` while the device is
busy (a table staged, armed or running, *or any unit ON*: a finished run holds its final
level only while the host keeps the session alive, e.g. by polling STATUS).  Each such
event, and every session OPEN and completed run, is printed on stdout by ``qcontrol
emulate``.
"""

from __future__ import annotations

import json
import math
import os
import select
import shutil
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from qcontrol import metrics
from qcontrol.hardware.device import Device, DeviceConfig
from qcontrol.hardware.ports import FdPort, Port
from qcontrol.hardware.protocol import RESOURCE_PLANT, RESOURCE_SIMULATION, DeviceState
from qcontrol.plant import Plant
from qcontrol.simulate import Response, residual
from qcontrol.ticks import timeline_from_ticks

__all__ = ["RESOURCE_PLANT", "RESOURCE_SIMULATION", "Emulator", "serve_pty", "simulate_executed"]

REPORT_FORMAT = "qcontrol.emulator_report/2"
#: a report samples the simulated angle at most this many times (whatever the run's length)
MAX_SAMPLES = 2001
#: overshoot and settling time (dense evaluations) only for responses up to this long ...
METRICS_SPAN_S = 60.0
#: ... and at most this many periods of the plant's fastest dynamics (the metrics' grid steps at
#: 1/64 of the period and 1/4 of the lag's tau; 60 s at the thesis's 16.1 Hz is 966 periods)
METRICS_CYCLES = 1000.0
#: replies the host has not read yet, at most (older ones are dropped: the device never blocks)
OUTBOX_BYTES = 4096
#: a WRITE resource's JSON may nest at most this deep (a plant needs 2)
MAX_JSON_DEPTH = 8
#: run reports kept in memory (:attr:`Emulator.reports`); ``--report FILE`` holds every run
REPORT_HISTORY = 100
#: repeated event lines of one kind (STOP, session, note) are printed at most once per this many
#: seconds; the rest are counted and summarised ("STOP x N more in the last second")
LOG_PERIOD_S = 1.0


def json_depth(data: bytes) -> int:
    """Deepest nesting of ``[`` / ``{`` in JSON text (strings skipped), without parsing it.

    Examples
    --------
    >>> from qcontrol.hardware.emulator import json_depth
    >>> json_depth(b'{"a": [1, {"b": "[[["}]}'), json_depth(b"[" * 10000)
    (3, 10000)
    """
    depth = deepest = 0
    in_string = escaped = False
    for byte in data:
        if in_string:
            if escaped:
                escaped = False
            elif byte == 0x5C:  # backslash
                escaped = True
            elif byte == 0x22:
                in_string = False
        elif byte == 0x22:
            in_string = True
        elif byte in (0x5B, 0x7B):
            depth += 1
            deepest = max(deepest, depth)
        elif byte in (0x5D, 0x7D):
            depth -= 1
    return deepest


def plant_from_json(data: bytes, *, where: str = "plant sent by the host") -> Plant:
    """Parse a WRITE of the plant resource: bounded depth, strict JSON, ``Plant``'s rules.

    Anything else raises ``ValueError`` (the device answers ``NAK BAD_DATA``): nesting
    deeper than :data:`MAX_JSON_DEPTH`, NaN/Infinity, unknown keys, and values ``Plant``
    refuses (its parameter ranges, e.g. ``FREQUENCY_RANGE_HZ``, keep every plant it builds
    simulable).

    Examples
    --------
    >>> import json, qcontrol as qc
    >>> from qcontrol.hardware.emulator import plant_from_json
    >>> plant_from_json(json.dumps(qc.Plant.thesis().to_dict()).encode()) == qc.Plant.thesis()
    True
    >>> plant_from_json(b"[" * 100000)
    Traceback (most recent call last):
    ...
    ValueError: plant sent by the host: JSON nested 100000 deep (at most 8)
    >>> plant_from_json(b'{"natural_frequency_hz": 1e-300, "damping_ratio": 0.19, "residue": 6650}')
    Traceback (most recent call last):
    ...
    ValueError: plant sent by the host: natural_frequency_hz=1e-300 must be within [0.001, 1e+06] Hz (the
    physically meaningful range qcontrol computes exactly)
    """
    depth = json_depth(data)
    if depth > MAX_JSON_DEPTH:
        raise ValueError(f"{where}: JSON nested {depth} deep (at most {MAX_JSON_DEPTH})")

    def refuse(constant: str) -> None:
        raise ValueError(f"{where}: {constant} is not a number")

    try:
        raw = json.loads(data.decode("utf-8"), parse_constant=refuse)
        plant = Plant.from_dict(raw, where=where)
    except (TypeError, KeyError, UnicodeDecodeError, RecursionError) as error:
        raise ValueError(f"{where}: not a plant ({type(error).__name__}: {error})") from None
    return plant


def simulate_executed(plant: Plant, rows: Sequence[Any], *, tick_s: float, initial_level: int,
                      band: float = 0.02, sample_period_s: float = 1e-3) -> dict[str, Any]:
    """Simulated response to executed transitions (``tick, actuator, unit, state, level``).

    The plant is chosen for the move by the library's rule (``plant.for_command``); the response is
    the exact closed form from rest at ``initial_level``.  ``overshoot`` and
    ``settling_time_s`` are ``None`` for a zero net move (they are relative to the move).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.hardware.emulator import simulate_executed
    >>> rows = [(0, 0, 1, 1, 1), (0, 0, 2, 1, 2)]
    >>> r = simulate_executed(qc.Plant.thesis(), rows, tick_s=1e-5, initial_level=0)
    >>> r["final_level"], round(r["final_angle_deg"], 4), round(r["overshoot"], 3)
    (2, 1.2814, 0.544)
    >>> pulse = [(0, 0, 1, 1, 1), (5000, 0, 1, 0, 0)]
    >>> simulate_executed(qc.Plant.thesis(), pulse, tick_s=1e-5, initial_level=0)["settling_time_s"] is None
    True
    """
    command = timeline_from_ticks([r[0] for r in rows], [r[4] for r in rows], tick_s,
                                  initial_level=initial_level)
    model = plant.for_command(command)  # the one plant-per-move rule (§3.2.2)
    res = residual(model, command)
    moved = command.final_level != initial_level
    quiet = metrics.quiet_time(model, command, 0.01) if command.n_events else 0.0
    span = max(quiet, command.end_time) + 0.05
    # bounded, whatever the run's length or the plant's damping: at most MAX_SAMPLES samples
    period = max(sample_period_s, span / (MAX_SAMPLES - 1))
    t = np.arange(MAX_SAMPLES if period > sample_period_s else int(span / period) + 1) * period
    angle = Response(model, command).angle(t)
    tau = model.time_constant_s
    cycles = span / (model.period if tau is None else min(model.period, 16.0 * tau))
    dense = span <= METRICS_SPAN_S and cycles <= METRICS_CYCLES  # dense evaluations: bounded work
    return {
        "plant": model.describe(),
        "initial_level": initial_level,
        "final_level": command.final_level,
        "n_transitions": len(rows),
        "end_time_s": command.end_time,
        "final_angle_deg": float(model.angle_of_level(command.final_level)),
        "peak_angle_deg": float(angle.max()) if angle.size else 0.0,
        "overshoot": metrics.overshoot(model, command) if moved and dense else None,
        "residual_levels": res.amplitude,
        "settling_time_s": metrics.settling_time(model, command, band) if moved and dense else None,
        "metrics_note": "" if dense else (f"overshoot and settling not computed: the response lasts "
                                          f"{span:.6g} s, {cycles:.6g} cycles (more than {METRICS_SPAN_S:g} s "
                                          f"or {METRICS_CYCLES:g} cycles)"),
        "samples": {"period_s": period, "angle_deg": [round(float(a), 9) for a in angle]},
    }


class LineLimiter:
    """Event lines, at most one per kind every ``period_s`` (the rest counted, then summarised).

    A flood of requests (45 000 STOPs a second) must not become a flood of lines on a
    terminal or pipe that the serve loop then waits for: the first line of a kind in a
    period is emitted, later ones are counted and, once the period is over (at the next
    line of that kind or at :meth:`flush`, which the serve loop calls), summarised in one
    line ``"<kind> x N more in the last second (the last: ...)"``.

    Examples
    --------
    >>> from qcontrol.hardware.emulator import LineLimiter
    >>> now = [0.0]
    >>> log = LineLimiter(print, lambda: now[0])
    >>> for i in range(5):
    ...     log.say("STOP", f"STOP: all units OFF (#{i})")
    STOP: all units OFF (#0)
    >>> now[0] = 1.5; log.flush()
    STOP x 4 more in the last second (the last: STOP: all units OFF (#4))
    """

    def __init__(self, emit: Callable[[str], None], clock: Callable[[], float],
                 period_s: float = LOG_PERIOD_S) -> None:
        self._emit, self._clock, self.period_s = emit, clock, period_s
        self._windows: dict[str, list] = {}  # kind -> [window start, lines suppressed, last line]

    def say(self, kind: str, text: str) -> None:
        """Emit ``text`` unless a line of ``kind`` was emitted less than ``period_s`` ago (then count it).

        Examples
        --------
        >>> from qcontrol.hardware.emulator import LineLimiter
        >>> now = [0.0]
        >>> log = LineLimiter(print, lambda: now[0])
        >>> log.say("STOP", "STOP 1"); log.say("session", "session 1"); log.say("STOP", "STOP 2")
        STOP 1
        session 1
        >>> now[0] = 1.0; log.say("STOP", "STOP 3")
        STOP x 1 more in the last second (the last: STOP 2)
        STOP 3
        """
        now = self._clock()
        window = self._windows.get(kind)
        if window is not None and now - window[0] < self.period_s:
            window[1] += 1
            window[2] = text
            return
        self._summarise(kind)
        self._windows[kind] = [now, 0, text]
        self._emit(text)

    def flush(self) -> None:
        """Summarise every kind whose period is over.

        Examples
        --------
        >>> from qcontrol.hardware.emulator import LineLimiter
        >>> now = [0.0]
        >>> log = LineLimiter(print, lambda: now[0])
        >>> log.say("STOP", "STOP 1"); log.say("STOP", "STOP 2"); log.flush()   # the second still counted
        STOP 1
        >>> now[0] = 2.0; log.flush()
        STOP x 1 more in the last second (the last: STOP 2)
        """
        now = self._clock()
        for kind in [k for k, w in self._windows.items() if now - w[0] >= self.period_s]:
            self._summarise(kind)
            del self._windows[kind]

    def _summarise(self, kind: str) -> None:
        window = self._windows.get(kind)
        if window is not None and window[1]:
            period = "second" if self.period_s == 1.0 else f"{self.period_s:g} s"
            self._emit(f"{kind} x {window[1]} more in the last {period} (the last: {window[2]})")
            window[1] = 0


class Emulator:
    """The device state machine plus the plant model: what ``qcontrol emulate`` runs.

    Parameters
    ----------
    config : DeviceConfig, optional
        Identity and limits of the emulated driver.
    plant : Plant, optional
        Model the executed command is simulated on when the host sends none (default:
        the thesis's 2nd-order model with both actuators, levels -16..16).
    speed : float
        Simulated seconds per wall second while a table runs (``inf``: at once).
    report_path : path, optional
        Write every run report (JSON list) there (by the simulation worker, never under
        the lock the I/O thread takes); :attr:`reports` keeps the last
        :data:`REPORT_HISTORY` in memory.
    trigger_after_s : float, optional
        The emulated *hardware* trigger input fires this many wall seconds after a table
        starts waiting for it (``None``: only a software TRIGGER starts it).
    clock : callable
        Wall clock in seconds (``time.monotonic``; tests pass a fake to step time).
    on_message : callable, optional
        Receives one line per event (session opened, link lost, watchdog, run complete,
        plant notes); ``qcontrol emulate`` prints them.  Repeated STOP, session and note
        lines are rate-limited (:class:`LineLimiter`).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.export import build_table
    >>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort
    >>> emulator = Emulator()
    >>> tl = qc.Timeline(times=[0.0, 0.012], deltas=[3, 1], plant=qc.Plant.thesis(order=3))
    >>> with Adapter(LoopbackPort(emulator)) as host:
    ...     report = host.run(build_table(tl))
    >>> report.matches_table, emulator.reports[-1]["final_level"], emulator.reports[-1]["plant_source"]
    (True, 4, 'host')
    """

    def __init__(self, config: DeviceConfig | None = None, *, plant: Plant | None = None,
                 speed: float = math.inf, report_path: str | Path | None = None,
                 trigger_after_s: float | None = None, clock: Callable[[], float] = time.monotonic,
                 on_message: Callable[[str], None] | None = None) -> None:
        if not speed > 0:
            raise ValueError(f"{speed=} must be > 0 (simulated seconds per wall second; inf = at once)")
        if trigger_after_s is not None and not (math.isfinite(trigger_after_s) and trigger_after_s >= 0):
            raise ValueError(f"{trigger_after_s=} must be a finite number of seconds >= 0 (or None)")
        self.config = config or DeviceConfig()
        self.own_plant_given = plant is not None
        self.plant = plant or Plant.thesis(pair=True)
        self.session_plant: Plant | None = None
        self.speed = float(speed)
        self.report_path = Path(report_path) if report_path else None
        self.trigger_after_s = trigger_after_s
        self.reports: deque[dict[str, Any]] = deque(maxlen=REPORT_HISTORY)
        self.runs_reported = 0  # every run, completed or cut short, gets the next number
        self._reports_written = 0
        self._clock = clock
        self._on_message = on_message
        self._log = LineLimiter(self._say, clock)
        self.device = Device(self.config, resources={RESOURCE_SIMULATION: self._report_bytes},
                             writers={RESOURCE_PLANT: self._set_plant}, on_event=self._event)
        self._running_since: float | None = None
        self._waiting_since: float | None = None
        self._lock = threading.Lock()
        self._pending = 0  # runs whose simulation has not finished
        self._worker: ThreadPoolExecutor | None = None
        self.replies_dropped = 0

    # ------------------------------------------------------------------ device hooks
    def _say(self, text: str) -> None:
        if self._on_message is not None:
            self._on_message(text)

    def _event(self, kind: str, device: Device) -> None:
        if kind in ("run_complete", "run_cut_short"):
            self._completed(device, cut_short_by="" if kind == "run_complete" else device.cut_short_by)
            return
        if kind == "stop":
            state, level = device.stop_state
            self._log.say("STOP", f"STOP: all units OFF (the device was {state.name} at level {level})")
            return
        self.session_plant = None  # a new session (or none) simulates on the emulator's plant again
        if kind == "open" and device.opened is not None:
            host = f" (host {device.host!r})" if device.host else ""
            self._log.say("session", f"{device.opened.describe()}: all units OFF{host}")

    def _set_plant(self, data: bytes) -> None:
        plant = plant_from_json(data)
        if self.own_plant_given and plant != self.plant:
            self._log.say("note", f"note: the host's plant ({plant.describe()}) replaces the emulator's "
                                  f"--plant ({self.plant.describe()}) for this session")
        self.session_plant = plant

    def _completed(self, device: Device, *, cut_short_by: str = "") -> None:
        """Queue the run's simulation on the worker thread: the device answers on meanwhile."""
        log = device.executed_rows()
        rows = [(r.tick, r.actuator, r.unit, r.state, r.level) for r in log]
        ran = [row for row, r in zip(rows, log, strict=True) if not r.safety]
        plant = self.session_plant or self.plant
        if self.session_plant is not None:
            source = "host"
        elif self.own_plant_given:
            source = "emulator --plant"
        else:
            source = "emulator default (thesis 2nd order, levels -16..16)"
        self.runs_reported += 1
        run = self.runs_reported
        head = {"format": REPORT_FORMAT, "device_id": self.config.device_id, "run": run,
                "session": device.session, "completed": not cut_short_by,
                "ended_by": cut_short_by or "last row", "rows_run": len(ran), "table_rows": device.run_rows,
                "tick_s": self.config.tick_ns * 1e-9, "plant_source": source,
                "transitions": [list(r) for r in ran],
                "safety_off_rows": [list(row) for row, r in zip(rows, log, strict=True) if r.safety]}
        if cut_short_by:
            self._log.say("cut short", f"run {run} cut short by {cut_short_by} after {len(ran)} of "
                                       f"{device.run_rows} rows: all units OFF")
        with self._lock:
            self._pending += 1
            if self._worker is None:
                self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="qcontrol-sim")
        self._worker.submit(self._simulate, head, plant, rows, device.run_initial_level, device.level)

    def _simulate(self, head: dict[str, Any], plant: Plant, rows: list, initial_level: int, level: int) -> None:
        """The worker thread: simulate, keep the report, write the file; the lock is held only to
        append to :attr:`reports` (the I/O thread's READ takes it too, and must never wait)."""
        try:
            try:
                report = {**head, **simulate_executed(plant, rows, tick_s=head["tick_s"],
                                                      initial_level=initial_level)}
                text = ""
            except Exception as error:  # noqa: BLE001 - the worker's boundary: a failure is reported, never lost
                report = {**head, "simulation_error": f"{type(error).__name__}: {error}"}
                text = f" (simulation failed: {error})"
            with self._lock:
                self.reports.append(report)
            if self.report_path is not None:
                self._write_report(report)
            ran, safety = head["rows_run"], len(head["safety_off_rows"])
            off = f" + {safety} safety OFF row(s)" if safety else ""
            if head["completed"]:
                what = f"run {head['run']} complete: {ran} transitions{off}"
            else:
                what = (f"run {head['run']} (cut short by {head['ended_by']}) reported: {ran} of "
                        f"{head['table_rows']} rows run{off}")
            self._say(f"{what}, final level {level} (simulated on {head['plant_source']} plant){text}")
        finally:
            with self._lock:
                self._pending -= 1

    def _write_report(self, report: dict[str, Any]) -> None:
        """Add ``report`` to the ``--report`` file (a JSON list of every run), atomically: the file
        is copied, the report appended, the copy renamed; a reader never sees half a file."""
        path = self.report_path
        assert path is not None
        text = json.dumps(report, indent=1, allow_nan=False)
        partial = path.with_name(path.name + ".partial")
        if self._reports_written == 0 or not path.exists():
            partial.write_text(f"[\n{text}\n]", encoding="utf-8")
        else:
            shutil.copyfile(path, partial)
            with partial.open("r+b") as out:  # the list ends in "\n]": replace that by ",\n<report>\n]"
                out.seek(-2, os.SEEK_END)
                out.write(f",\n{text}\n]".encode())
        os.replace(partial, path)
        self._reports_written += 1

    def wait_for_reports(self, timeout_s: float = 30.0) -> bool:
        """Wait (at most ``timeout_s``) until every queued simulation is reported; whether it was.

        Examples
        --------
        >>> from qcontrol.hardware import Emulator
        >>> Emulator().wait_for_reports(0.1)
        True
        """
        deadline = time.monotonic() + timeout_s
        while self._pending:
            if time.monotonic() > deadline:
                return False
            time.sleep(0.002)
        return True

    def _report_bytes(self) -> bytes:
        with self._lock:
            if self._pending:  # never wait for a simulation: say it is coming
                return json.dumps({"pending": True, "runs_pending": self._pending}).encode("utf-8")
            if not self.reports:
                return b""
            summary = {k: v for k, v in self.reports[-1].items()
                       if k not in ("samples", "transitions", "safety_off_rows")}
        return json.dumps(summary, allow_nan=False).encode("utf-8")

    # ------------------------------------------------------------------ feeding
    def feed(self, data: bytes) -> bytes:
        """Bytes in from the host -> reply bytes (and execution in simulated time).

        Examples
        --------
        >>> from qcontrol.hardware import Emulator
        >>> from qcontrol.hardware.protocol import FrameDecoder, MsgType, encode_frame
        >>> FrameDecoder().feed(Emulator().feed(encode_frame(MsgType.STATUS, 1)))[0].type == 0x88
        True
        """
        self.tick()  # bring simulated time up to now, so the reply (e.g. STATUS) is current
        reply = self.device.receive(data)
        self.tick()
        return reply

    def tick(self) -> None:
        """Advance a running table (to its end, or by the elapsed wall time × speed) and
        fire the emulated hardware trigger when it is due.

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort
        >>> now = [0.0]                                   # a wall clock the example steps by hand
        >>> emulator = Emulator(speed=1.0, clock=lambda: now[0])
        >>> with Adapter(LoopbackPort(emulator)) as host:
        ...     _ = host.upload(build_table(qc.Timeline(times=[0.0, 0.01], deltas=[1, 1]))); host.arm()
        ...     host.start()
        ...     now[0] = 0.005; emulator.tick()
        ...     halfway = emulator.device.level
        ...     now[0] = 0.011; emulator.tick()
        >>> halfway, emulator.device.level, emulator.device.state.name
        (1, 2, 'DONE')
        """
        device = self.device
        now = self._clock()
        if device.state == DeviceState.WAIT_TRIGGER:
            if self._waiting_since is None:
                self._waiting_since = now
            if self.trigger_after_s is not None and now - self._waiting_since >= self.trigger_after_s:
                device.trigger()
        else:
            self._waiting_since = None
        if device.state != DeviceState.RUNNING:
            self._running_since = None
            return
        if math.isinf(self.speed):
            device.run_to_end()
            return
        if self._running_since is None:
            self._running_since = now
        elapsed = (now - self._running_since) * self.speed
        target = int(elapsed / (self.config.tick_ns * 1e-9) + 1e-6)  # whole ticks elapsed (no float shortfall)
        device.advance(max(0, target - device.clock))

    def lose_link(self, reason: str) -> None:
        """The I/O loop lost the host (``reason`` is printed): all units OFF, session over.

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort
        >>> from qcontrol.hardware.protocol import nak_code_name
        >>> emulator = Emulator(on_message=print)
        >>> host = Adapter(LoopbackPort(emulator), host_name="lab pc")
        >>> _ = host.run(build_table(qc.Timeline(times=[0.0], deltas=[3])))
        session 1; the device was IDLE with all units OFF: all units OFF (host 'lab pc')
        run 1 complete: 3 transitions, final level 3 (simulated on emulator default (thesis 2nd order,
        levels -16..16) plant)
        >>> emulator.lose_link("cable pulled")
        cable pulled: all units OFF
        >>> emulator.device.level, nak_code_name(emulator.device.status().last_error)   # units were ON
        (0, 'LINK_LOST')
        """
        was_busy = self.device.busy()
        self.device.link_lost()
        self._say(f"{reason}: all units OFF" + ("" if was_busy else " (nothing was running)"))

    # ------------------------------------------------------------------ I/O loop
    def serve(self, port: Port, *, watchdog_s: float | None = 2.0, reconnect: bool = False,
              max_seconds: float | None = None) -> str:
        """Serve the protocol on ``port`` until hang-up (or ``max_seconds``); returns why.

        With ``reconnect`` (a pty the emulator owns) a hang-up switches all units OFF
        and the loop waits for the host to come back.  The watchdog switches all units
        OFF when no valid frame arrived for ``watchdog_s`` while the device is busy.

        Examples
        --------
        >>> from qcontrol.hardware import Emulator
        >>> from qcontrol.hardware.ports import open_port
        >>> port = open_port("loop://")  # a loopback: the emulator hears only itself
        >>> Emulator().serve(port, max_seconds=0.05)
        'time limit'
        >>> port.close()
        """
        if watchdog_s is not None and not (math.isfinite(watchdog_s) and watchdog_s > 0):
            raise ValueError(f"{watchdog_s=} must be a positive, finite number of seconds (None: no watchdog)")
        outbox = Outbox(port)
        last_frame = self._clock()
        started = last_frame
        heard = self.device.session_frames
        connected = False
        while max_seconds is None or self._clock() - started < max_seconds:
            try:
                # bounded reads: the watchdog below runs between them, whatever the host sends
                data = port.read(min(port.in_waiting or 1, 4096))
            except OSError as error:
                if connected or self.device.busy():
                    self.lose_link(f"link lost ({error})")
                connected = False
                outbox.clear()
                if not reconnect:
                    return f"link lost: {error}"
                time.sleep(0.01)
                continue
            now = self._clock()
            if data:
                connected = True
                outbox.push(self.feed(data))
                if self.device.session_frames != heard:  # a frame of the session (or an OPEN)
                    heard = self.device.session_frames
                    last_frame = now
            else:
                self.tick()
            dropped = outbox.dropped
            outbox.flush()  # never blocks: what the host does not read is dropped, oldest first
            if outbox.dropped and not dropped:
                self._say(f"the host does not read its replies: dropping the oldest (output bounded to "
                          f"{OUTBOX_BYTES} bytes)")
            self.replies_dropped = outbox.dropped
            self._log.flush()
            if watchdog_s is not None and self.device.busy() and now - last_frame > watchdog_s:
                self.lose_link(f"watchdog: no valid frame for {watchdog_s:g} s (last one "
                               f"{now - last_frame:.3f} s ago)")
        return "time limit"


class Outbox:
    """Replies waiting for the host, bounded: written without blocking, the oldest dropped.

    A device must never block on its output (a host that writes but never reads would
    stop the watchdog): :meth:`flush` writes what the port takes at once
    (``write_timeout = 0``), and :meth:`push` drops the oldest whole replies beyond
    ``limit`` bytes (a reply already half on the wire is finished first).

    Examples
    --------
    >>> from qcontrol.hardware.emulator import Outbox
    >>> class Full:                       # a port whose reader never reads
    ...     write_timeout = 2.0
    ...     def write(self, data): return 0
    >>> box = Outbox(Full(), limit=10)
    >>> for reply in (b"aaaa\\x00", b"bbbb\\x00", b"cccc\\x00"):
    ...     box.push(reply)
    >>> box.flush(); box.pending, box.dropped
    (10, 1)
    """

    def __init__(self, port: Port, limit: int = OUTBOX_BYTES) -> None:
        self.port = port
        self.limit = limit
        self._replies: deque[bytes] = deque()
        self._head_sent = 0
        self.pending = 0
        self.dropped = 0
        try:
            port.write_timeout = 0  # non-blocking writes (pyserial, FdPort)
        except AttributeError:
            pass

    def push(self, reply: bytes) -> None:
        """Queue ``reply`` (all its frames); drop the oldest unsent replies beyond the limit."""
        if not reply:
            return
        self._replies.append(reply)
        self.pending += len(reply)
        while self.pending > self.limit and len(self._replies) > 1:
            keep_head = self._head_sent > 0
            victim = self._replies[1] if keep_head else self._replies[0]
            if keep_head:
                del self._replies[1]
            else:
                self._replies.popleft()
            self.pending -= len(victim)
            self.dropped += 1

    def flush(self) -> None:
        """Write what the port accepts now (``OSError`` of a hung-up port: everything dropped)."""
        if self._replies and not self._writable():
            return
        while self._replies:
            head = self._replies[0]
            try:
                written = self.port.write(head[self._head_sent :]) or 0
            except OSError:
                self.clear()
                return
            self._head_sent += written
            self.pending -= written
            if self._head_sent < len(head):
                return
            self._replies.popleft()
            self._head_sent = 0

    def _writable(self) -> bool:
        # pyserial's non-blocking write spins while the line is full: ask select first
        fileno = getattr(self.port, "fileno", None)
        if fileno is None:
            return True
        try:
            return bool(select.select([], [fileno()], [], 0)[1])
        except (OSError, ValueError, TypeError):
            return True

    def clear(self) -> None:
        """Drop everything (the host hung up)."""
        self._replies.clear()
        self._head_sent = self.pending = 0


def serve_pty(emulator: Emulator, watchdog_s: float | None, max_seconds: float | None, described: str) -> str:
    """Serve ``emulator`` on a new pseudo-terminal (POSIX) until the link ends; the first line
    printed names the pty, the second describes the device.  Returns why it stopped.

    Examples
    --------
    >>> from qcontrol.hardware.emulator import serve_pty
    >>> callable(serve_pty)   # exercised over a real pty by tests/test_hardware_pty.py
    True
    """
    import tty  # POSIX only

    master, slave = os.openpty()
    tty.setraw(slave)
    path = os.ttyname(slave)
    os.close(slave)  # the host's open() makes the pty live; its close() is a hang-up
    print(f"qcontrol emulator (device id {emulator.config.device_id}) listening on {path}", flush=True)
    print(described, flush=True)
    port = FdPort(master, timeout=0.01)
    try:
        return emulator.serve(port, watchdog_s=watchdog_s, reconnect=True, max_seconds=max_seconds)
    finally:
        port.close()

