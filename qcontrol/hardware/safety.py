"""Host-side safety checks: what a table must satisfy before a single byte of it is sent.

:func:`check_table_for_device` is called by every backend's ``upload`` (serial
:class:`~qcontrol.hardware.Adapter` and :class:`~qcontrol.hardware.nifpga.NiFpgaTarget`)
with the identity the device reported.  The device checks all of this again itself
(docs/protocol.md); refusing on the host gives a clearer message and keeps a bad table
off the wire.
"""

from __future__ import annotations

from qcontrol.export.table import SwitchingTable
from qcontrol.hardware.device import CLOCK_MAX
from qcontrol.hardware.protocol import Identity
from qcontrol.plant import Plant

__all__ = ["check_start_units", "check_table_for_device", "mask_units"]


def check_table_for_device(table: SwitchingTable, identity: Identity, plant: Plant | None = None) -> None:
    """Refuse (``ValueError``) a table this device must not receive.

    Checked, in this order: every level within the plant's bounds (the plant given, else
    the table's, else the table's own bounds) and within the device's units; the units per
    actuator and the table's declared bounds (the device refuses bounds beyond its units);
    the tick (a multiple of the device tick); the capacity; the last row's time on the
    device's 32-bit run clock; and the per-unit minimum switching interval the device
    enforces (``identity.min_interval_ticks``), with advice on whether an allocation
    policy can meet it.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.export import build_table
    >>> from qcontrol.hardware import check_table_for_device
    >>> from qcontrol.hardware.protocol import Identity
    >>> dev = Identity(1, 2, 16, 10_000, 4096, 90, "emulator")
    >>> table = build_table(qc.Timeline(times=[0.0], deltas=[4]))
    >>> check_table_for_device(table, dev, qc.Plant.thesis().replace(max_level=3))
    Traceback (most recent call last):
    ...
    ValueError: row 3 commands level 4, outside the plant's bounds [0, 3]: not sent
    >>> fast = build_table(qc.Timeline(times=[0.0, 6.5e-4], deltas=[1, -1]), min_interval_s=0)
    >>> try:
    ...     check_table_for_device(fast, dev)
    ... except ValueError as error:
    ...     print(str(error).split(";")[1].strip())
    no allocation policy can fix this: at t=0.00065 s actuator 0 must switch 1 unit OFF and none has
    rested 0.9 ms since its last switch (the best-rested one would make an ON pulse of 0.65 ms, from
    t=0.0 s to t=0.00065 s). Design the command with a minimum pulse width, e.g. qc.pursuit(...,
    min_on_time_s=0.0009), or lower the minimum interval (min_interval_s, --min-interval) if the
    hardware allows
    """
    model = plant if plant is not None else table.plant
    lo, hi = (model.min_level, model.max_level) if model is not None else (table.min_level, table.max_level)
    units = identity.units_per_actuator
    levels = [table.initial_level, *table.level.tolist()]
    for i, level in enumerate(levels):
        if not lo <= level <= hi:
            where = "the initial level" if i == 0 else f"row {i - 1}"
            raise ValueError(f"{where} commands level {level}, outside the plant's bounds "
                             f"[{lo}, {hi}]: not sent")
        if abs(level) > units:
            raise ValueError(f"level {level} needs more than the device's {units} units per actuator: not sent")
    if table.units_per_actuator != units:
        raise ValueError(f"the table is for {table.units_per_actuator} units per actuator, "
                         f"the device has {units}: not sent")
    if not -units <= table.min_level <= table.max_level <= units:
        raise ValueError(f"the table's level bounds [{table.min_level}, {table.max_level}] exceed the device's "
                         f"{units} units per actuator ([-{units}, {units}]): not sent")
    if table.tick_ns % identity.tick_ns:
        raise ValueError(f"the table tick {table.tick_ns} ns is not a multiple of the device tick "
                         f"{identity.tick_ns} ns: re-export with --tick {identity.tick_ns / 1000:g}us")
    if table.n_rows > identity.max_rows:
        raise ValueError(f"the table has {table.n_rows} rows, more than the device's capacity of "
                         f"{identity.max_rows}: not sent")
    scale = table.tick_ns // identity.tick_ns
    if table.n_rows and int(table.tick[-1]) * scale > CLOCK_MAX:
        last = float(table.time_s[-1])
        raise ValueError(f"the last row at t={last!r} s is beyond the device's 32-bit run clock "
                         f"({CLOCK_MAX * identity.tick_ns * 1e-9:.6g} s at {identity.tick_ns} ns): not sent")
    min_ticks = -(-identity.min_interval_ticks // scale)  # the device's minimum, in table ticks (rounded up)
    try:
        table.check_unit_interval(min_ticks, rule="the device's minimum switching interval")
    except ValueError as error:
        raise ValueError(f"not sent to device {identity.device_id} ({identity.name}): {error}") from None


def mask_units(masks: tuple[int, int]) -> list[tuple[int, int]]:
    """The ``(actuator, unit)`` pairs ON in a pair of unit masks (bit ``k − 1`` = unit ``k``).

    Examples
    --------
    >>> from qcontrol.hardware.safety import mask_units
    >>> mask_units((0b101, 0)), mask_units((0, 0b1))
    ([(0, 1), (0, 3)], [(1, 1)])
    """
    return [(side, bit + 1) for side, mask in enumerate(masks) for bit in range(mask.bit_length())
            if mask >> bit & 1]


def check_start_units(table: SwitchingTable, masks: tuple[int, int]) -> None:
    """Refuse (``ValueError``) a table that does not start from the units the device holds.

    The device starts a table only if its live ON units equal the table's initial units
    (docs/protocol.md, rule 2), and nothing but a run switches units ON; every session
    begins with all units OFF (OPEN), as do STOP and a link loss.  So a table that starts
    elsewhere is refused here, before its upload, with what to do instead: a timeline that
    starts at level 0 from rest, or the move from rest prepended
    (:func:`qcontrol.export.from_rest`, ``--from-rest``); a table continuing a run the
    device still holds must be allocated from exactly those units (``initial_units``).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.export import build_table
    >>> from qcontrol.hardware.safety import check_start_units
    >>> check_start_units(build_table(qc.Timeline(times=[0.0], deltas=[2])), (0, 0))   # fine
    >>> check_start_units(build_table(qc.Timeline.step(4, 8)), (0, 0))
    Traceback (most recent call last):
    ...
    ValueError: the table starts from level 4 (units ON 0xf/0x0) but the device holds every unit OFF
    (level 0, as every session starts): not sent. Send a timeline that starts at level 0, or prepend the
    move from rest 0 -> 4 (--from-rest of qcontrol send / export, on the timeline;
    qcontrol.export.from_rest)
    """
    wanted = (table.initial_mask(0), table.initial_mask(1))
    live = (int(masks[0]), int(masks[1]))
    if live == wanted:
        return
    start = f"the table starts from level {table.initial_level} (units ON 0x{wanted[0]:x}/0x{wanted[1]:x})"
    if live == (0, 0):
        raise ValueError(f"{start} but the device holds every unit OFF (level 0, as every session starts): "
                         "not sent. Send a timeline that starts at level 0, or prepend the move from rest "
                         f"0 -> {table.initial_level} (--from-rest of qcontrol send / export, on the timeline; "
                         "qcontrol.export.from_rest)")
    level = live[0].bit_count() - live[1].bit_count()
    raise ValueError(f"{start} but the device holds level {level} (units ON 0x{live[0]:x}/0x{live[1]:x}, the "
                     "end of its last run): not sent. Build the table from those units "
                     f"(build_table(..., initial_units={mask_units(live)})), or stop() first (all OFF) and "
                     "send a table that starts at level 0")
