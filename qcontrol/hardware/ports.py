"""Port objects with pyserial's interface (``read``, ``write``, ``in_waiting``, ``close``).

The adapter and the emulator talk to "a port": a :class:`serial.Serial` from
``serial.serial_for_url`` (device paths and URLs such as ``loop://``, ``socket://``,
``rfc2217://``), or one of these:

:class:`FdPort`        a raw file descriptor, e.g. the master side of a pseudo-terminal
:class:`LoopbackPort`  an in-process wire to an emulated device (no OS involved)
:class:`FaultyPort`    wraps any port and corrupts, drops, duplicates frames or "unplugs"
                       the cable, to exercise the protocol's error handling
"""

from __future__ import annotations

import errno
import os
import select
import struct
import time
from collections.abc import Callable
from typing import Protocol

__all__ = ["FaultyPort", "FdPort", "LoopbackPort", "Port", "open_port"]


class Port(Protocol):
    """The part of pyserial's ``Serial`` the hardware code uses.

    Examples
    --------
    >>> from qcontrol.hardware.ports import open_port
    >>> port = open_port("loop://")     # pyserial's loopback has the Port interface
    >>> port.write(b"\\x00"), port.in_waiting, port.read(1)
    (1, 1, b'\\x00')
    >>> port.close()
    """

    timeout: float | None

    @property
    def in_waiting(self) -> int: ...

    def read(self, size: int = 1) -> bytes: ...

    def write(self, data: bytes) -> int | None: ...

    def close(self) -> None: ...


def open_port(url: str, *, baudrate: int = 115200, timeout: float = 0.01, exclusive: bool = True) -> Port:
    """Open a serial device path or pyserial URL (``serial.serial_for_url``), exclusively.

    ``exclusive`` takes an advisory lock (``flock``, pyserial's ``exclusive=True``), so a
    second program opening the same port this way is refused instead of sharing the
    line: two hosts on one port would take each other's replies.

    Examples
    --------
    >>> from qcontrol.hardware.ports import open_port
    >>> port = open_port("loop://")
    >>> port.write(b"ping"), port.read(4)
    (4, b'ping')
    >>> port.close()
    """
    import serial

    try:
        return serial.serial_for_url(url, baudrate=baudrate, timeout=timeout, write_timeout=2.0,
                                     exclusive=exclusive)
    except (serial.SerialException, ValueError) as error:
        if "exclusively lock" in str(error):
            raise OSError(f"cannot open port {url!r}: another program has it open (exclusive lock): two hosts "
                          "on one port would take each other's replies") from None
        raise OSError(f"cannot open port {url!r}: {error}") from None


class FdPort:
    """A port over a raw file descriptor (pty master, pipe pair, socket).

    ``read(size)`` waits up to ``timeout`` for the first byte, then returns what is
    there (at most ``size``).  A hang-up of the other side raises :class:`OSError`
    (``EIO`` on a pty master whose slave is closed).  ``write`` waits up to
    ``write_timeout`` seconds for the other side to take everything (``OSError`` after);
    with ``write_timeout = 0`` it never waits and returns how many bytes were taken
    (the descriptors are non-blocking).

    Examples
    --------
    >>> import os, tty
    >>> from qcontrol.hardware.ports import FdPort
    >>> master, slave = os.openpty(); tty.setraw(slave)
    >>> port = FdPort(master, timeout=0.5)
    >>> os.write(slave, b"hello")
    5
    >>> port.read(16)
    b'hello'
    >>> port.close(); os.close(slave)
    >>> read_end, write_end = os.pipe()
    >>> loop = FdPort(read_end, write_fd=write_end, timeout=0.0)   # a pipe: it reads what it writes
    >>> loop.write(b"stale"), loop.in_waiting
    (5, 5)
    >>> loop.reset_input_buffer(); loop.read(16)
    b''
    >>> loop.write(b"ping"), loop.read(16)
    (4, b'ping')
    >>> loop.close()
    """

    def __init__(self, fd: int, *, timeout: float | None = 0.01, write_fd: int | None = None,
                 write_timeout: float = 2.0) -> None:
        self.fd = fd
        self.write_fd = fd if write_fd is None else write_fd
        self.timeout = timeout
        self.write_timeout = write_timeout
        for each in {self.fd, self.write_fd}:
            os.set_blocking(each, False)

    @property
    def in_waiting(self) -> int:
        import fcntl  # POSIX only: imported here so the package imports everywhere
        import termios

        try:
            raw = fcntl.ioctl(self.fd, termios.FIONREAD, b"\0\0\0\0")
        except OSError:
            return 0
        return struct.unpack("i", raw)[0]

    def read(self, size: int = 1) -> bytes:
        """Up to ``size`` bytes; waits ``timeout`` for the first; ``OSError`` on hang-up."""
        ready, _, _ = select.select([self.fd], [], [], self.timeout)
        if not ready:
            return b""
        try:
            data = os.read(self.fd, max(1, size))
        except BlockingIOError:
            return b""
        if not data:
            raise OSError(errno.EIO, "the other side hung up (end of file)")
        return data

    def reset_input_buffer(self) -> None:
        """Discard whatever has been received and not read yet (as pyserial's)."""
        while select.select([self.fd], [], [], 0)[0]:
            try:
                if not os.read(self.fd, 4096):
                    return
            except OSError:  # BlockingIOError: nothing left after all
                return

    def write(self, data: bytes) -> int:
        """Write everything, waiting up to ``write_timeout`` (``OSError`` after); with
        ``write_timeout = 0`` write what fits now and return its length."""
        view = memoryview(bytes(data))
        if not self.write_timeout:
            try:
                return os.write(self.write_fd, view) if view else 0
            except BlockingIOError:
                return 0
        deadline = time.monotonic() + self.write_timeout
        while view:
            _, ready, _ = select.select([], [self.write_fd], [], max(0.0, deadline - time.monotonic()))
            if not ready:
                raise OSError(errno.ETIMEDOUT, "write timed out (the other side does not read)")
            try:
                written = os.write(self.write_fd, view)
            except BlockingIOError:
                continue
            view = view[written:]
        return len(data)

    def close(self) -> None:
        """Close the descriptor(s)."""
        for fd in {self.fd, self.write_fd}:
            try:
                os.close(fd)
            except OSError:
                pass


class LoopbackPort:
    """In-process wire to anything with ``feed(bytes) -> bytes`` (an emulator).

    Writes are delivered at once; replies wait in a buffer for :meth:`read`.  An empty
    read sleeps ``timeout`` like a real port (so callers' timeouts are real time).

    Examples
    --------
    >>> from qcontrol.hardware.ports import LoopbackPort
    >>> class Echo:
    ...     def feed(self, data): return data.upper()
    >>> port = LoopbackPort(Echo())
    >>> port.write(b"abc"), port.read(10)
    (3, b'ABC')
    >>> _ = port.write(b"xyz"); port.reset_input_buffer(); port.in_waiting
    0
    >>> port.close(); port.read(1)
    Traceback (most recent call last):
    ...
    OSError: [Errno 5] port is closed
    """

    def __init__(self, target, *, timeout: float | None = 0.005) -> None:
        self.target = target
        self.timeout = timeout
        self._buffer = bytearray()
        self.closed = False

    @property
    def in_waiting(self) -> int:
        return len(self._buffer)

    def write(self, data: bytes) -> int:
        """Deliver ``data`` to the target at once; its reply waits for :meth:`read`."""
        if self.closed:
            raise OSError(errno.EIO, "port is closed")
        self._buffer += self.target.feed(bytes(data))
        return len(data)

    def reset_input_buffer(self) -> None:
        """Discard unread replies."""
        self._buffer.clear()

    def read(self, size: int = 1) -> bytes:
        """Up to ``size`` buffered bytes; sleeps ``timeout`` when there are none."""
        if self.closed:
            raise OSError(errno.EIO, "port is closed")
        if not self._buffer:
            if self.timeout:
                time.sleep(self.timeout)
            return b""
        out = bytes(self._buffer[:size])
        del self._buffer[:size]
        return out

    def close(self) -> None:
        """Further reads and writes raise ``OSError``."""
        self.closed = True


#: fault actions a plan can return for a written frame
ACTIONS = ("pass", "drop", "duplicate", "corrupt", "unplug")


class FaultyPort:
    """Wrap a port and apply a fault plan to every frame the host writes.

    ``plan(index, frame) -> action`` is called with the running frame index (0-based)
    and the frame's bytes (ending with the 0x00 delimiter); the action is one of
    ``"pass"``, ``"drop"`` (never sent), ``"duplicate"`` (sent twice), ``"corrupt"``
    (one byte flipped, the delimiter kept) or ``"unplug"`` (this and every later
    read/write raise :class:`OSError`, as when the cable is pulled; ``on_unplug`` is
    called once, e.g. to tell an emulated device).  A bare delimiter (the ``0x00`` an
    adapter sends before OPEN) is not a frame: it passes without consulting the plan.

    Examples
    --------
    >>> from qcontrol.hardware.ports import FaultyPort, LoopbackPort
    >>> class Echo:
    ...     def feed(self, data): return data
    >>> port = FaultyPort(LoopbackPort(Echo()), lambda i, f: "duplicate" if i == 0 else "drop")
    >>> port.write(b"a\\x00b\\x00"), port.read(10), port.log
    (4, b'a\\x00a\\x00', ['duplicate', 'drop'])
    >>> port.plan = lambda i, f: "pass"
    >>> _ = port.write(b"c\\x00"); port.port.in_waiting
    2
    >>> port.reset_input_buffer(); port.port.in_waiting
    0
    >>> port.close(); port.port.closed
    True
    """

    def __init__(self, port: Port, plan: Callable[[int, bytes], str], *,
                 on_unplug: Callable[[], None] | None = None) -> None:
        self.port = port
        self.plan = plan
        self.on_unplug = on_unplug
        self.log: list[str] = []
        self._pending = bytearray()
        self._unplugged = False

    @property
    def timeout(self) -> float | None:
        return self.port.timeout

    @timeout.setter
    def timeout(self, value: float | None) -> None:
        self.port.timeout = value

    @property
    def in_waiting(self) -> int:
        self._check()
        return self.port.in_waiting

    def _check(self) -> None:
        if self._unplugged:
            raise OSError(errno.EIO, "device unplugged")

    def write(self, data: bytes) -> int:
        """Split ``data`` into frames and apply the plan to each."""
        self._check()
        self._pending += data
        while b"\x00" in self._pending:
            end = self._pending.index(b"\x00") + 1
            frame = bytes(self._pending[:end])
            del self._pending[:end]
            if frame == b"\x00":
                self.port.write(frame)
                continue
            action = self.plan(len(self.log), frame)
            if action not in ACTIONS:
                raise ValueError(f"fault plan returned {action=}; expected one of {', '.join(ACTIONS)}")
            self.log.append(action)
            if action == "unplug":
                self._unplugged = True
                if self.on_unplug is not None:
                    self.on_unplug()
                self._check()
            elif action == "duplicate":
                self.port.write(frame + frame)
            elif action == "corrupt":
                damaged = bytearray(frame)
                position = len(damaged) // 2
                damaged[position] = damaged[position] ^ 0x5A or 0x01
                self.port.write(bytes(damaged))
            elif action == "pass":
                self.port.write(frame)
        return len(data)

    def read(self, size: int = 1) -> bytes:
        """Read from the wrapped port (``OSError`` once unplugged)."""
        self._check()
        return self.port.read(size)

    def reset_input_buffer(self) -> None:
        """Discard unread input of the wrapped port."""
        self._check()
        reset = getattr(self.port, "reset_input_buffer", None)
        if reset is not None:
            reset()

    def close(self) -> None:
        """Close the wrapped port."""
        self.port.close()
