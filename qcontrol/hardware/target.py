"""What every backend shares: the result objects and the run sequence on top of the basic
commands.

:class:`TableTarget` implements :meth:`~TableTarget.run` and :meth:`~TableTarget.wait`
once, on top of the commands a backend provides (``identify``, ``upload``, ``arm``,
``start``, ``trigger``, ``stop``, ``status``, ``executed_rows``; optionally
``send_plant`` and ``simulation_report``).  The serial
:class:`~qcontrol.hardware.Adapter` and :class:`~qcontrol.hardware.nifpga.NiFpgaTarget`
derive from it, so both run a table the same way:

1. identify the device and check the table against it, and against the units the device
   holds (a table starts only from those: all OFF in a new session); nothing is sent if
   it fails;
2. upload and verify (atomic on the device), send the plant for simulation if the device
   takes one, arm, start (now, or on a software or hardware trigger);
3. wait for the end — at most :func:`default_run_timeout` (derived from the table's
   duration) — failing fast with :class:`~qcontrol.hardware.errors.RunAborted` if the
   device leaves the run (STOP, link loss, watchdog) and naming its last error;
4. read back the executed transitions and compare them with the table.

Any error after the upload began sends STOP (all units OFF) before it propagates, unless
the link itself is gone (then the device switches everything OFF on its own).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from qcontrol.export.table import SwitchingTable
from qcontrol.hardware.device import ExecutedRow
from qcontrol.hardware.errors import HardwareError, LinkLost, RunAborted, RunTimeout, SessionTakenOver
from qcontrol.hardware.protocol import DeviceState, Identity, Status, nak_code_name
from qcontrol.hardware.safety import check_start_units, check_table_for_device
from qcontrol.plant import Plant

__all__ = ["TRIGGERS", "RunReport", "TableTarget", "UploadResult", "check_wait_seconds", "default_run_timeout"]

#: how a run starts: at once, on a software TRIGGER, or on the device's trigger input
TRIGGERS = ("now", "software", "hardware")


def check_wait_seconds(name: str, value: float | None, *, optional: bool = False) -> None:
    """Refuse (``ValueError`` naming ``name``) a wait that is not a positive, finite number of
    seconds (``None`` allowed when ``optional``: the default is used).

    Examples
    --------
    >>> from qcontrol.hardware.target import check_wait_seconds
    >>> check_wait_seconds("timeout_s", 2.5); check_wait_seconds("timeout_s", None, optional=True)
    >>> check_wait_seconds("--run-timeout", float("nan"))
    Traceback (most recent call last):
    ...
    ValueError: --run-timeout=nan must be a positive, finite number of seconds
    """
    if value is None and optional:
        return
    number = not isinstance(value, bool) and isinstance(value, (int, float))
    if not (number and math.isfinite(value) and value > 0):
        raise ValueError(f"{name}={value!r} must be a positive, finite number of seconds")


def default_run_timeout(table: SwitchingTable) -> float:
    """Seconds :meth:`TableTarget.run` waits for a run: ``2 s + 1.5 ×`` the table's duration.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.export import build_table
    >>> from qcontrol.hardware.target import default_run_timeout
    >>> default_run_timeout(build_table(qc.Timeline(times=[0.0, 0.36], deltas=[1, -1])))
    2.54
    """
    duration = float(table.time_s[-1]) if table.n_rows else 0.0
    return round(2.0 + 1.5 * duration, 9)


@dataclass(frozen=True)
class UploadResult:
    """What an upload took: rows, frames and bytes on the wire, resends, wall time, CRC-32.

    Examples
    --------
    >>> from qcontrol.hardware.target import UploadResult
    >>> u = UploadResult(rows=16, frames=4, bytes_sent=240, retransmissions=0, seconds=0.002, crc32=0)
    >>> u.rows_per_second, u.bytes_per_second
    (8000.0, 120000.0)
    """

    rows: int
    frames: int
    bytes_sent: int
    retransmissions: int
    seconds: float
    crc32: int

    @property
    def rows_per_second(self) -> float:
        """Rows uploaded per second of wall time."""
        return self.rows / self.seconds if self.seconds > 0 else float("inf")

    @property
    def bytes_per_second(self) -> float:
        """Bytes written per second of wall time (framing included)."""
        return self.bytes_sent / self.seconds if self.seconds > 0 else float("inf")


@dataclass(frozen=True)
class RunReport:
    """Result of :meth:`TableTarget.run`: identity, upload, final status, executed rows.

    ``matches_table`` says whether the executed transitions equal the table's rows
    (tick for tick in device ticks, unit for unit); ``simulation`` is the emulator's
    simulated response (``None`` on real hardware); ``plant_note`` says when that
    simulation is not on the table's plant.
    """

    identity: Identity
    upload: UploadResult
    status: Status
    executed: tuple[ExecutedRow, ...]
    matches_table: bool
    mismatch: str
    simulation: dict[str, Any] | None
    plant_note: str = ""

    def to_text(self) -> str:
        """Human summary (what ``qcontrol send`` prints).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort
        >>> pulse = build_table(qc.Timeline(times=[0.0, 0.05], deltas=[1, -1], plant=qc.Plant.thesis()))
        >>> with Adapter(LoopbackPort(Emulator())) as host:
        ...     text = host.run(pulse).to_text()
        >>> print(text.splitlines()[-1])
        simulated response (order 2, fn 14.4 Hz, zeta 0.19, 0.6407 deg/level, levels 0..16, plant from
        host): final 0.0000 deg, peak 0.9893 deg, residual vibration 1.208e+00 levels, settling n/a (no
        net move)
        """
        lines = [
            f"device {self.identity.device_id} ({self.identity.name}), protocol {self.identity.protocol}, "
            f"tick {self.identity.tick_ns} ns, capacity {self.identity.max_rows} rows",
            f"upload: {self.upload.rows} rows in {self.upload.frames} frames, {self.upload.bytes_sent} bytes, "
            f"{self.upload.retransmissions} resends, {self.upload.seconds * 1e3:.1f} ms "
            f"({self.upload.rows_per_second:.0f} rows/s), CRC-32 0x{self.upload.crc32:08x} verified",
            f"device state {self.status.state.name}, level {self.status.level}, "
            f"{len(self.executed)} transitions executed, runs {self.status.runs}",
            "executed transitions equal the table" if self.matches_table else f"MISMATCH: {self.mismatch}",
        ]
        if self.plant_note:
            lines.append(self.plant_note)
        sim = self.simulation
        if sim and "simulation_error" in sim:
            lines.append(f"simulated response: none (the device's simulation of this run failed: "
                         f"{sim['simulation_error']})")
        elif sim:
            settle = sim.get("settling_time_s")
            settling = "n/a (no net move)" if settle is None else f"{settle * 1e3:.2f} ms"
            lines.append(
                f"simulated response ({sim['plant']}, plant from {sim.get('plant_source', '?')}): final "
                f"{sim['final_angle_deg']:.4f} deg, peak {sim['peak_angle_deg']:.4f} deg, residual vibration "
                f"{sim['residual_levels']:.3e} levels, settling {settling}")
        return "\n".join(lines)


def compare_executed(table: SwitchingTable, executed: Sequence[ExecutedRow], scale: int) -> str:
    """``""`` if the non-safety executed rows equal the table (ticks × ``scale``), else why not.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.export import build_table
    >>> from qcontrol.hardware.device import ExecutedRow
    >>> from qcontrol.hardware.target import compare_executed
    >>> table = build_table(qc.Timeline(times=[0.0, 0.01], deltas=[1, 1]))
    >>> compare_executed(table, [ExecutedRow(0, 0, 1, 1, 1)], 1)
    '1 executed vs 2 table rows; first difference at row 1: None vs (1000, 0, 2, 1, 2)'
    """
    expected = [(t * scale, a, u, s, lv) for t, _, a, u, s, lv in table.rows()]
    got = [(r.tick, r.actuator, r.unit, r.state, r.level) for r in executed if not r.safety]
    if got == expected:
        return ""
    first = next((i for i, (g, e) in enumerate(zip(got, expected, strict=False)) if g != e),
                 min(len(got), len(expected)))
    mine = got[first] if first < len(got) else None
    theirs = expected[first] if first < len(expected) else None
    return (f"{len(got)} executed vs {len(expected)} table rows; first difference at row {first}: "
            f"{mine} vs {theirs}")


class TableTarget:
    """Base of the backends: :meth:`run` and :meth:`wait` over the basic commands.

    A subclass provides ``identify() -> Identity``, ``status() -> Status``,
    ``upload(table, plant=, start_units=) -> UploadResult`` (refusing a table that does not
    start from ``start_units``, by default :meth:`start_units`), ``arm()``, ``start(on_trigger=)``,
    ``trigger()``, ``stop()`` and ``executed_rows() -> list[ExecutedRow]``; it may
    override :meth:`send_plant` and :meth:`simulation_report` (a simulating device).
    """

    poll_period_s = 0.01

    # -- overridden by backends that simulate (the emulator over the serial protocol)
    def send_plant(self, plant: Plant) -> bool:
        """Give the device the plant to simulate the next run on; ``False`` if it has no use for one.

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.hardware.nifpga import NiFpgaTarget
        >>> NiFpgaTarget(session=None).send_plant(qc.Plant.thesis())   # an FPGA does not simulate
        False
        """
        return False

    def simulation_report(self) -> dict[str, Any] | None:
        """The device's simulated response to the last run (``None``: the device does not simulate).

        Examples
        --------
        >>> from qcontrol.hardware.nifpga import NiFpgaTarget
        >>> NiFpgaTarget(session=None).simulation_report() is None   # no simulated response on hardware
        True
        """
        return None

    def start_units(self) -> tuple[int, int]:
        """The ON-unit masks the device will hold when a table uploaded now starts.

        The live units (STATUS): uploading does not switch units, and a table starts only
        from exactly the units the device holds.  A backend whose upload switches all
        OFF first returns ``(0, 0)``.

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort
        >>> with Adapter(LoopbackPort(Emulator())) as host:
        ...     fresh = host.start_units()             # a new session: all OFF
        ...     _ = host.run(build_table(qc.Timeline(times=[0.0], deltas=[3])))
        ...     held = host.start_units()              # the run ended holding units 1..3
        >>> fresh, held
        ((0, 0), (7, 0))
        """
        return self.status().masks

    # -- the shared sequence
    def wait(self, *, until: tuple[DeviceState, ...] = (DeviceState.DONE,),
             while_in: tuple[DeviceState, ...] = (DeviceState.RUNNING, DeviceState.WAIT_TRIGGER),
             timeout_s: float = 30.0, period_s: float | None = None, what: str = "the run") -> Status:
        """Poll STATUS until the state is one of ``until``; fail fast if it leaves ``while_in``.

        Polling is also the heartbeat that keeps the device's watchdog from switching
        everything OFF.  Raises :class:`~qcontrol.hardware.errors.RunAborted` (naming the
        device's last error and the rows executed) as soon as the state is neither in
        ``until`` nor in ``while_in`` (e.g. IDLE after a STOP or a link loss), and
        :class:`~qcontrol.hardware.errors.RunTimeout` after ``timeout_s``.

        Examples
        --------
        >>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort, RunAborted
        >>> with Adapter(LoopbackPort(Emulator())) as host:   # nothing was started
        ...     host.wait(timeout_s=1.0)
        Traceback (most recent call last):
        ...
        qcontrol.hardware.errors.RunAborted: the run was aborted: the device is IDLE (last error:
        none), 0 transitions executed
        """
        period = self.poll_period_s if period_s is None else period_s
        deadline = time.monotonic() + timeout_s
        while True:
            status = self.status()
            if status.state in until:
                return status
            if status.state not in while_in:
                error = nak_code_name(status.last_error) if status.last_error else "none"
                raise RunAborted(f"{what} was aborted: the device is {status.state.name} (last error: "
                                 f"{error}), {status.executed} transitions executed", status)
            if time.monotonic() > deadline:
                raise RunTimeout(f"{what} did not end within {timeout_s:g} s: the device is still "
                                 f"{status.state.name} ({status.executed} transitions executed)", status)
            time.sleep(period)

    def run(self, table: SwitchingTable, *, plant: Plant | None = None, trigger: str | None = None,
            timeout_s: float | None = None, trigger_timeout_s: float = 60.0) -> RunReport:
        """Identify, check, upload, verify, arm, start, wait for the end, read back what ran.

        Parameters
        ----------
        table : SwitchingTable
            The table to run (checked against the device first; nothing is sent if
            it must not run there).
        plant : Plant, optional
            Level bounds to enforce and model to simulate on (default: the table's).
        trigger : {None, "now", "software", "hardware"}
            Start at once (default), with a software TRIGGER, or when the device's
            trigger input fires (waits up to ``trigger_timeout_s``).
        timeout_s : float, optional
            Longest wait for the run (default :func:`default_run_timeout`).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.export import build_table
        >>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort
        >>> table = build_table(qc.Timeline(times=[0.0, 0.02], deltas=[2, 1]))
        >>> with Adapter(LoopbackPort(Emulator(trigger_after_s=0.0))) as host:
        ...     report = host.run(table, trigger="hardware")
        >>> report.matches_table, report.status.state.name
        (True, 'DONE')
        """
        mode = "now" if trigger is None else trigger
        if mode not in TRIGGERS:
            raise ValueError(f"{trigger=} must be one of {', '.join(TRIGGERS)} (or None: now)")
        check_wait_seconds("timeout_s", timeout_s, optional=True)
        check_wait_seconds("trigger_timeout_s", trigger_timeout_s)
        identity = self.identify()
        check_table_for_device(table, identity, plant)  # before anything is sent
        start_units = self.start_units()
        check_start_units(table, start_units)
        model = plant if plant is not None else table.plant
        try:
            upload = self.upload(table, plant=plant, start_units=start_units)
            sent_plant = self.send_plant(model) if model is not None else False
            self.arm()
            self.start(on_trigger=mode != "now")
            if mode == "software":
                self.trigger()
            elif mode == "hardware":
                self.wait(until=(DeviceState.RUNNING, DeviceState.DONE), while_in=(DeviceState.WAIT_TRIGGER,),
                          timeout_s=trigger_timeout_s, what="the wait for the hardware trigger")
            status = self.wait(timeout_s=default_run_timeout(table) if timeout_s is None else timeout_s)
        except BaseException as error:
            self._stop_after(error)
            raise
        executed = tuple(self.executed_rows())
        mismatch = compare_executed(table, executed, table.tick_ns // identity.tick_ns)
        simulation = self.simulation_report()
        return RunReport(identity, upload, status, executed, not mismatch, mismatch, simulation,
                         _plant_note(table, model, simulation, sent_plant))

    def _stop_after(self, error: BaseException) -> None:
        """Send the safety STOP and record its outcome on ``error`` (``safety_outcome``, and a note)."""
        if isinstance(error, LinkLost):
            outcome = "STOP not sent: the link is gone (the device switches every unit OFF on link loss)"
        elif isinstance(error, SessionTakenOver):
            outcome = "STOP not sent: another host's session owns the device now (its OPEN switched all OFF)"
        else:
            try:
                self.stop()
            except HardwareError as stop_error:
                last = getattr(self, "last_status", None)
                held = "units may still be ON" + (f" (last STATUS before the error: {last.state.name} at level "
                                                   f"{last.level})" if last is not None else "")
                first_line = str(stop_error).splitlines()[0]
                outcome = (f"STOP after the error failed too ({first_line}): {held}; switch the driver off "
                           "by hand")
            else:
                outcome = "STOP sent after the error: every unit is OFF"
        error.add_note(outcome)
        try:
            error.safety_outcome = outcome  # type: ignore[attr-defined]
        except AttributeError:  # an exception type with __slots__: the note still carries it
            pass


def _plant_note(table: SwitchingTable, model: Plant | None, simulation: dict[str, Any] | None,
                sent: bool) -> str:
    """What to say about the plant the device simulated on ("" if it is the table's, or there is no
    simulation: a report whose simulation failed carries no plant, :meth:`RunReport.to_text` says so).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.export import build_table
    >>> from qcontrol.hardware.target import _plant_note
    >>> table = build_table(qc.Timeline(times=[0.0], deltas=[1], plant=qc.Plant.thesis()))
    >>> _plant_note(table, table.plant, {"simulation_error": "OverflowError: ..."}, True)
    ''
    """
    if not simulation or "plant" not in simulation:
        return ""
    if model is None:
        return (f"note: the table carries no plant: the device simulated on its own ({simulation['plant']}, "
                f"{simulation.get('plant_source', '?')})")
    expected = model.for_command(table.to_timeline()).describe()  # the one plant-per-move rule
    if simulation["plant"] != expected:
        how = "" if sent else " (it did not take the plant sent)"
        return (f"note: the device simulated on {simulation['plant']}{how}, not on the table's plant "
                f"({expected}): its residual and settling differ from the export's quantization report")
    return ""
