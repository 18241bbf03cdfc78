"""Hardware: the binary protocol to the PZT drivers, the host adapter, the device emulator.

Index
-----
:class:`Adapter`
    host side over a serial port / pyserial URL: session (OPEN, token),
    identify, upload in chunks (stop-and-wait or a window), verify (CRC-32),
    arm, start (now / on a software or hardware trigger), stop, status, ``run``
:mod:`.target`
    :class:`TableTarget` (``run``/``wait`` shared by every backend),
    :class:`RunReport`, :class:`UploadResult`
:mod:`.safety`
    :func:`check_table_for_device` (what is checked before anything is sent)
:mod:`.errors`
    :class:`HardwareError` and its subclasses
:class:`Device`
    the device side as firmware implements it: a pure state machine
:class:`Emulator`
    the device against the plant model in simulated time (``qcontrol emulate``)
:mod:`.protocol`
    framing (COBS + CRC-16/CCITT), message types, payloads
:mod:`.ports`
    :class:`FdPort` (pty master), :class:`LoopbackPort` (in-process),
    :class:`FaultyPort` (fault injection)
:mod:`.nifpga`
    optional NI-FPGA DMA-FIFO backend (extra ``nifpga``; tested against a
    fake session only)

See ``docs/protocol.md``.

Examples
--------
>>> import qcontrol as qc
>>> from qcontrol.export import build_table
>>> from qcontrol.hardware import Adapter, Emulator, LoopbackPort
>>> table = build_table(qc.Timeline(times=[0.0, 0.02], deltas=[2, 1]))
>>> with Adapter(LoopbackPort(Emulator())) as host:
...     report = host.run(table)
>>> report.matches_table, [r.unit for r in report.executed]
(True, [1, 2, 3])
"""

from qcontrol.lazy import lazy_names

#: the public names and the module each comes from, imported on first use (PEP 562):
#: importing one submodule (as the CLI's argument parsers do) does not load the others
_PUBLIC = {
    **dict.fromkeys(("Adapter",), "qcontrol.hardware.adapter"),
    **dict.fromkeys(("Device", "DeviceConfig", "ExecutedRow"), "qcontrol.hardware.device"),
    **dict.fromkeys(("Emulator", "simulate_executed"), "qcontrol.hardware.emulator"),
    **dict.fromkeys(("DeviceRefused", "HardwareError", "LinkLost", "LinkTimeout",
                    "ResourceChanged", "RunAborted", "RunTimeout", "SessionTakenOver",
                    "WrongDevice"), "qcontrol.hardware.errors"),
    **dict.fromkeys(("FaultyPort", "FdPort", "LoopbackPort", "open_port"),
                    "qcontrol.hardware.ports"),
    **dict.fromkeys(("DeviceState", "Identity", "MsgType", "Nak", "NakCode", "SessionInfo",
                    "Status"), "qcontrol.hardware.protocol"),
    **dict.fromkeys(("check_table_for_device",), "qcontrol.hardware.safety"),
    **dict.fromkeys(("RunReport", "TableTarget", "UploadResult", "default_run_timeout"),
                    "qcontrol.hardware.target"),
}


__getattr__, __dir__ = lazy_names(__name__, _PUBLIC, globals())

__all__ = [
    "Adapter",
    "Device",
    "DeviceConfig",
    "DeviceRefused",
    "DeviceState",
    "Emulator",
    "ExecutedRow",
    "FaultyPort",
    "FdPort",
    "HardwareError",
    "Identity",
    "LinkLost",
    "LinkTimeout",
    "LoopbackPort",
    "MsgType",
    "Nak",
    "NakCode",
    "ResourceChanged",
    "RunAborted",
    "RunReport",
    "RunTimeout",
    "SessionInfo",
    "SessionTakenOver",
    "Status",
    "TableTarget",
    "UploadResult",
    "WrongDevice",
    "check_table_for_device",
    "default_run_timeout",
    "open_port",
    "simulate_executed",
]
