"""Errors of the hardware link (all ``OSError``, so the CLI prints them as one line).

:class:`HardwareError`  base of everything below
:class:`LinkTimeout`    no valid reply within the timeout, after every retry
:class:`LinkLost`       the port failed (device unplugged, pty closed, read/write error)
:class:`WrongDevice`    not the device expected (id, magic, protocol version, actuators, payload)
:class:`DeviceRefused`  the device answered NAK (``.nak`` has the code and its message)
:class:`RunAborted`     a started run ended without finishing (STOP, link loss, watchdog, OPEN)
:class:`RunTimeout`     a run (or the wait for its trigger) took longer than allowed
:class:`SessionTakenOver` another host opened a session on the device (named in the message)
:class:`ResourceChanged` a multi-part READ saw the resource change between its pieces

Every error raised after an upload began carries ``safety_outcome``: one line saying
whether the safety STOP that followed worked (``qcontrol`` prints it on its own line).

A table that must not be sent raises ``ValueError`` instead (nothing went on the wire).
"""

from __future__ import annotations

from qcontrol.hardware.protocol import Nak, Status

__all__ = ["DeviceRefused", "HardwareError", "LinkLost", "LinkTimeout", "ResourceChanged", "RunAborted",
           "RunTimeout", "SessionTakenOver", "WrongDevice"]


class HardwareError(OSError):
    """Base of every link / device error (an ``OSError``: the CLI prints one line).

    ``safety_outcome`` (``""`` unless set) says what the safety STOP after the error did;
    ``qcontrol`` prints it on a line of its own, so it survives the one-line error.

    Examples
    --------
    >>> from qcontrol.hardware.errors import HardwareError
    >>> error = HardwareError("no reply to START")
    >>> error.safety_outcome = "STOP after the error failed too: the device may still be RUNNING at level 3"
    >>> str(error), error.safety_outcome.split(":")[0]
    ('no reply to START', 'STOP after the error failed too')
    """

    safety_outcome: str = ""


class LinkTimeout(HardwareError):
    """No valid reply within the timeout, after every retry."""


class LinkLost(HardwareError):
    """The port failed (device unplugged, pty closed, read/write error)."""


class WrongDevice(HardwareError):
    """The device is not the one expected (id, magic, protocol version, actuators, payload size)."""


class SessionTakenOver(HardwareError):
    """Another host opened a session on the device: ours ended (the message names that host)."""


class ResourceChanged(HardwareError):
    """A multi-part READ saw the resource change between pieces (every retry): never a false result."""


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
