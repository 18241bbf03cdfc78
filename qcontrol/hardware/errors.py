"""Errors of the hardware link (all ``OSError``, so the CLI prints them as one line).

:class:`HardwareError`  base of everything below
:class:`LinkTimeout`    no valid reply within the timeout, after every retry
:class:`LinkLost`       the port failed (device unplugged, pty closed, read/write error)
:class:`WrongDevice`    not the device expected (id, magic, protocol version, actuators, payload)
:class:`DeviceRefused`  the device answered NAK (``.nak`` has the code and its message)
:class:`RunAborted`     a started run ended without finishing (STOP, link loss, watchdog, OPEN)
:class:`RunTimeout`     a run (or the wait for its trigger) took longer than allowed

A table that must not be sent raises ``ValueError`` instead (nothing went on the wire).
"""

from __future__ import annotations

from qcontrol.hardware.protocol import Nak, Status

__all__ = ["DeviceRefused", "HardwareError", "LinkLost", "LinkTimeout", "RunAborted", "RunTimeout",
           "WrongDevice"]


class HardwareError(OSError):
    """Base of every link / device error (an ``OSError``: the CLI prints one line)."""


class LinkTimeout(HardwareError):
    """No valid reply within the timeout, after every retry."""


class LinkLost(HardwareError):
    """The port failed (device unplugged, pty closed, read/write error)."""


class WrongDevice(HardwareError):
    """The device is not the one expected (id, magic, protocol version, actuators, payload size)."""


class DeviceRefused(HardwareError):
    """The device answered NAK; ``.nak`` holds the code, detail and its message.

    Examples
    --------
    >>> from qcontrol.hardware.errors import DeviceRefused
    >>> from qcontrol.hardware.protocol import Nak, NakCode
    >>> str(DeviceRefused("ARM", Nak(0x05, NakCode.BAD_STATE, 0, "ARM needs a verified table")))
    'device refused ARM: BAD_STATE (ARM needs a verified table)'
    """

    def __init__(self, request: str, nak: Nak) -> None:
        super().__init__(f"device refused {request}: {nak.code_name} ({nak.message})")
        self.nak = nak


class RunAborted(HardwareError):
    """A run stopped before its last row (``.status`` is the device's status then)."""

    def __init__(self, message: str, status: Status) -> None:
        super().__init__(message)
        self.status = status


class RunTimeout(HardwareError):
    """A run, or the wait for its trigger, outlasted its timeout (``.status`` at the end)."""

    def __init__(self, message: str, status: Status) -> None:
        super().__init__(message)
        self.status = status
