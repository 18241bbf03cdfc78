"""``qcontrol send``, ``qcontrol emulate`` and ``qcontrol link-test``: thin CLI handlers over the
hardware package.

``send FILE --port DEV`` takes a timeline (``qcontrol.timeline/1``; built into a table
with the same ``--tick/--policy/--min-interval/--from-rest`` options as ``export``) or an
exported table file (CSV / JSON / C header; those options are then refused: the table is
already built), opens a session (all units OFF), uploads, verifies, runs it and prints the
device's report.  A session starts with every unit OFF, so the table must start at level
0: one that does not is refused before the port is even opened (``--from-rest`` prepends
the designed move from rest).  It exits 0 when the executed transitions equal the table,
1 otherwise, and 2 with one ``qcontrol: error: ...`` line on any link, device or input error
(plus a ``qcontrol: safety: ...`` line saying what the safety STOP did, when one was sent).

``link-test --port DEV`` is what to run first on new hardware: round-trip time of STATUS,
then a short fault-free upload and the same upload with faults injected on the host side
(a dropped, a damaged and a duplicated frame), each verified by the device's CRC and then
discarded with STOP — nothing runs, no unit moves.
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import TYPE_CHECKING

from qcontrol.cli import COMMANDS
from qcontrol.cli.emulate import add_emulator_arguments, check_int_option, run_emulator
from qcontrol.cli.export import (
    add_table_options,
    given_table_options,
    table_from_args,
    table_plant,
    timeline_from_args,
)
from qcontrol.cli.support import load_timeline, read_text
from qcontrol.durations import format_tick

if TYPE_CHECKING:
    from qcontrol.export.table import SwitchingTable
    from qcontrol.plant import Plant

# The export and hardware libraries (and numpy) are imported inside the commands, so that
# ``send/link-test/emulate --help`` build their parsers light (issue 9, item 15).

__all__ = ["add_hardware_commands"]


def _table(args: argparse.Namespace) -> tuple[SwitchingTable, Plant | None]:
    from qcontrol.export.formats import loads
    from qcontrol.export.table import TABLE_FORMAT
    from qcontrol.scenario import load_plant  # the scenario layer (YAML), loaded when used

    text = read_text(args.file, "timeline or table")
    given_plant = load_plant(args.plant) if args.plant else None
    if TABLE_FORMAT.split("/")[0] in text[:4000]:
        table = loads(text, where=args.file)
        given = given_table_options(args)
        if given:
            raise ValueError(
                f"{', '.join(given)} cannot be applied to {args.file}: it is already a switching table "
                f"(tick {format_tick(table.tick_s)}, policy {table.policy}, minimum interval "
                f"{table.min_interval_s * 1e3:g} ms); export the timeline again with those options, or send "
                "the timeline itself")
        return table, given_plant if given_plant is not None else table.plant
    timeline = load_timeline(args.file)
    plant, origin = table_plant(args, timeline)
    return table_from_args(args, timeline_from_args(args, timeline, plant), plant, origin), plant


def _check_send_options(args: argparse.Namespace) -> None:
    from qcontrol.hardware.target import check_wait_seconds

    check_int_option("--baud", args.baud, 1, 2**31 - 1)
    check_wait_seconds("--timeout", args.timeout)
    check_int_option("--retries", args.retries, 0, 1000)
    if args.device_id is not None:
        check_int_option("--device-id", args.device_id, 0, 2**32 - 1)
    check_wait_seconds("--run-timeout", args.run_timeout, optional=True)
    check_wait_seconds("--trigger-timeout", args.trigger_timeout)
    check_int_option("--window", args.window, 1, 16)


def _cmd_send(args: argparse.Namespace) -> int:
    from qcontrol.hardware.adapter import Adapter
    from qcontrol.hardware.safety import check_start_units

    _check_send_options(args)
    table, plant = _table(args)
    check_start_units(table, (0, 0))  # the session about to open switches every unit OFF
    with Adapter.open(args.port, baudrate=args.baud, timeout_s=args.timeout, retries=args.retries,
                      expected_device_id=args.device_id, window=args.window) as host:
        report = host.run(table, plant=plant, trigger=args.trigger, timeout_s=args.run_timeout,
                          trigger_timeout_s=args.trigger_timeout)
        session = host.session
    from qcontrol.synth.rest import describe_from_rest

    if describe_from_rest(table.timeline_meta):
        print(describe_from_rest(table.timeline_meta))
    print(f"table: {table.n_rows} rows, tick {format_tick(table.tick_s)}, policy {table.policy}, "
          f"levels {table.initial_level} -> {table.final_level}")
    if session is not None:
        print(f"{session.describe()}; all units OFF before the upload")
    print(report.to_text())
    return 0 if report.matches_table else 1


#: the fault plan of link-test's second upload: frame index -> what happens to it on the host side
LINK_TEST_FAULTS = {2: "drop", 4: "corrupt", 6: "duplicate"}


def link_test_table(rows: int):
    """The table ``link-test`` uploads: a 1 ms pulse train (each row toggles one unit; never run).

    Examples
    --------
    >>> from qcontrol.cli.hardware import link_test_table
    >>> link_test_table(64).n_rows
    64
    """
    from qcontrol.export.table import build_table
    from qcontrol.timeline import Timeline

    times = [i * 1e-3 for i in range(rows)]
    return build_table(Timeline(times=times, deltas=[1 if i % 2 == 0 else -1 for i in range(rows)]),
                       policy="fifo")


def _cmd_link_test(args: argparse.Namespace) -> int:
    from qcontrol.hardware.adapter import Adapter
    from qcontrol.hardware.ports import FaultyPort
    from qcontrol.hardware.safety import check_table_for_device
    from qcontrol.hardware.target import check_wait_seconds

    check_int_option("--baud", args.baud, 1, 2**31 - 1)
    check_wait_seconds("--timeout", args.timeout)
    check_int_option("--rows", args.rows, 1, 100_000)
    check_int_option("--pings", args.pings, 1, 100_000)
    check_int_option("--window", args.window, 1, 16)
    table = link_test_table(args.rows)
    with Adapter.open(args.port, baudrate=args.baud, timeout_s=args.timeout, retries=3,
                      window=args.window) as host:
        identity = host.identify()
        if args.rows > identity.max_rows:  # before any timing: the uploads could never be verified
            raise ValueError(f"--rows={args.rows} exceeds the device's capacity of {identity.max_rows} rows "
                             f"(device {identity.device_id}): give --rows {identity.max_rows} or fewer")
        check_table_for_device(table, identity)
        print(f"device {identity.device_id} ({identity.name}), protocol {identity.protocol}, tick "
              f"{identity.tick_ns} ns, capacity {identity.max_rows} rows, max payload {identity.max_payload} "
              f"bytes; {host.session.describe() if host.session else 'no session'}")
        rtts = []
        for _ in range(args.pings):
            started = time.perf_counter()
            host.status()
            rtts.append(time.perf_counter() - started)
        print(f"round trip (STATUS, n={args.pings}): median {statistics.median(rtts) * 1e3:.2f} ms, max "
              f"{max(rtts) * 1e3:.2f} ms")
        results = []
        for name, plan in (("fault-free", {}), ("fault-injected (drop, corrupt, duplicate)", LINK_TEST_FAULTS)):
            port = host.port
            if plan:
                host.port = FaultyPort(port, lambda i, frame, plan=plan: plan.get(i, "pass"))
            try:
                upload = host.upload(table)
            finally:
                host.port = port
            host.stop()  # discard the verified table: nothing runs
            results.append(upload)
            print(f"{name} upload: {upload.rows} rows in {upload.frames} frames, {upload.bytes_sent} bytes, "
                  f"{upload.seconds * 1e3:.1f} ms ({upload.rows_per_second:,.0f} rows/s, "
                  f"{upload.bytes_per_second:,.0f} bytes/s), {upload.retransmissions} resends, CRC-32 "
                  f"0x{upload.crc32:08x} verified by the device")
        print(f"link OK: both uploads verified; damaged replies {host.damaged_replies}, device reports of "
              f"damaged frames {host.bad_frame_naks}; the device was left with every unit OFF (STOP)")
    return 0


def _cmd_emulate(args: argparse.Namespace) -> int:
    return run_emulator(args)


def add_hardware_commands(sub: argparse._SubParsersAction) -> None:
    """Register ``qcontrol send``, ``qcontrol emulate`` and ``qcontrol link-test`` on the CLI's subparsers.

    Examples
    --------
    >>> import argparse
    >>> from qcontrol.cli.hardware import add_hardware_commands
    >>> parser = argparse.ArgumentParser(); add_hardware_commands(parser.add_subparsers())
    >>> args = parser.parse_args(["send", "tl.json", "--port", "/dev/ttyUSB0", "--trigger", "hardware"])
    >>> args.retries, args.trigger, args.run_timeout
    (3, 'hardware', None)
    """
    p = sub.add_parser("send", help=COMMANDS["send"])
    p.add_argument("file", help="timeline JSON, or a switching table (CSV / JSON / C header)")
    p.add_argument("--port", required=True, help="serial device path or pyserial URL (115200 8N1 raw)")
    p.add_argument("--baud", type=int, default=115200, help="baud rate (default 115200)")
    p.add_argument("--device-id", type=int, help="refuse any device with another id")
    p.add_argument("--timeout", type=float, default=0.5,
                   help="seconds to wait for each reply before resending (default 0.5)")
    p.add_argument("--retries", type=int, default=3, help="resends of a request before giving up (default 3)")
    p.add_argument("--trigger", choices=("software", "hardware"),
                   help="start on the trigger: 'software' sends TRIGGER at once; 'hardware' waits for the "
                        "device's trigger input (default: start now)")
    p.add_argument("--trigger-timeout", type=float, default=60.0,
                   help="seconds to wait for the hardware trigger (default 60)")
    p.add_argument("--run-timeout", type=float,
                   help="seconds to wait for the run to end (default: 2 s + 1.5 x the table's duration)")
    p.add_argument("--window", type=int, default=1,
                   help="CHUNKs in flight during the upload (default 1: stop-and-wait; up to 16)")
    add_table_options(p)
    p.set_defaults(run=_cmd_send)

    p = sub.add_parser("link-test", help=COMMANDS["link-test"])
    p.add_argument("--port", required=True, help="serial device path or pyserial URL (115200 8N1 raw)")
    p.add_argument("--baud", type=int, default=115200, help="baud rate (default 115200)")
    p.add_argument("--timeout", type=float, default=0.5, help="seconds to wait for each reply (default 0.5)")
    p.add_argument("--rows", type=int, default=256, help="rows of the test table (default 256)")
    p.add_argument("--pings", type=int, default=50, help="STATUS round trips to time (default 50)")
    p.add_argument("--window", type=int, default=1, help="CHUNKs in flight (default 1: stop-and-wait)")
    p.set_defaults(run=_cmd_link_test)

    p = sub.add_parser("emulate", help=COMMANDS["emulate"])
    add_emulator_arguments(p)
    p.set_defaults(run=_cmd_emulate)
