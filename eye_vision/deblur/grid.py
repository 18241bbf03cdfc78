"""The FFT grid of a deconvolution plan: mirror padding (§5.2.2, eqs 33–34) and real transforms.

A frame (stacked channels ``(C, rows, cols)``, float32) is mirror-padded on every side
(the flipped-image padding of Fig 56), extended to a fast FFT length
(``scipy.fft.next_fast_len``), transformed with ``scipy.fft`` real transforms using
``workers`` threads, and cropped back after the inverse.  When the kernel lies in its
centre row (pure pan) or centre column (pure tilt), the other axis needs neither padding
nor a transform: the grid then transforms one axis only.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
import scipy.fft as sfft

__all__ = ["Grid", "kernel_axes", "kernel_extent"]


def kernel_extent(kernel: np.ndarray) -> tuple[int, int]:
    """Span ``(rows, cols)`` of the non-zero support of ``kernel`` (the ``k`` of eqs 21, 33–34).

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.deblur.grid import kernel_extent
    >>> k = np.zeros((5, 5)); k[2, 0:3] = 1
    >>> kernel_extent(k)
    (1, 3)
    """
    rows = np.flatnonzero(kernel.any(axis=1))
    cols = np.flatnonzero(kernel.any(axis=0))
    return (int(rows[-1] - rows[0] + 1), int(cols[-1] - cols[0] + 1))


def kernel_axes(kernel: np.ndarray) -> tuple[int, ...]:
    """Image axes the kernel blurs: ``(-1,)`` for a centre-row kernel, ``(-2,)`` for a
    centre-column kernel, else ``(-2, -1)``.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.deblur.grid import kernel_axes
    >>> k = np.zeros((5, 5)); k[2, 0:3] = 1
    >>> kernel_axes(k), kernel_axes(k.T), kernel_axes(np.ones((3, 3)))
    ((-1,), (-2,), (-2, -1))
    """
    rows, cols = kernel.shape
    nonzero_rows = np.flatnonzero(kernel.any(axis=1))
    nonzero_cols = np.flatnonzero(kernel.any(axis=0))
    if nonzero_rows.tolist() == [rows // 2]:
        return (-1,)
    if nonzero_cols.tolist() == [cols // 2]:
        return (-2,)
    return (-2, -1)


@dataclass(frozen=True)
class Grid:
    """Padded FFT grid for frames of ``rows × cols`` pixels.

    Parameters
    ----------
    rows, cols : int
        Frame size.
    pad : (int, int)
        Mirror padding on each side (rows, cols); an axis that is not transformed gets none.
    axes : tuple of int
        Transformed image axes (``-2`` rows, ``-1`` cols).
    workers : int
        Threads for ``scipy.fft``.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.deblur.grid import Grid
    >>> g = Grid(480, 640, pad=(0, 20), axes=(-1,), workers=1)
    >>> g.shape, g.offset
    ((480, 720), (0, 20))
    >>> x = np.random.default_rng(0).random((1, 480, 640), dtype=np.float32)
    >>> bool(np.allclose(g.crop(g.inverse(g.forward(g.pad_frame(x)))), x, atol=1e-6))
    True
    """

    rows: int
    cols: int
    pad: tuple[int, int]
    axes: tuple[int, ...]
    workers: int = -1

    def __post_init__(self) -> None:
        pad_rows, pad_cols = (int(v) for v in self.pad)
        if pad_rows < 0 or pad_cols < 0:
            raise ValueError(f"pad={self.pad!r} must be >= 0 on both axes")
        pad_rows = pad_rows if -2 in self.axes else 0
        pad_cols = pad_cols if -1 in self.axes else 0
        object.__setattr__(self, "pad", (pad_rows, pad_cols))
        workers = self.workers
        if workers is not None and (isinstance(workers, bool) or not isinstance(workers, (int, np.integer))
                                    or not (workers == -1 or workers >= 1)):
            raise ValueError(f"workers={workers!r} must be a positive integer, or -1 for all CPUs")
        workers = (os.cpu_count() or 1) if workers in (-1, None) else int(workers)
        object.__setattr__(self, "workers", workers)

    @property
    def shape(self) -> tuple[int, int]:
        """Padded size ``(rows, cols)`` (a fast FFT length on every transformed axis)."""
        rows = self.rows + 2 * self.pad[0]
        cols = self.cols + 2 * self.pad[1]
        if -2 in self.axes:
            rows = sfft.next_fast_len(rows, real=True)
        if -1 in self.axes:
            cols = sfft.next_fast_len(cols, real=True)
        return (rows, cols)

    @property
    def offset(self) -> tuple[int, int]:
        """Where the frame starts inside the padded grid (the leading pad)."""
        return self.pad

    @property
    def fft_lengths(self) -> tuple[int, ...]:
        """Lengths of the transformed axes, in ``axes`` order."""
        return tuple(self.shape[a] for a in self.axes)

    def pad_frame(self, stack: np.ndarray, dtype=np.float32) -> np.ndarray:
        """Mirror-pad a ``(C, rows, cols)`` stack to :attr:`shape` (flipped copies, Fig 56).

        The copy converts to ``dtype`` on the way (one pass over the frame, not two).

        Examples
        --------
        >>> import numpy as np
        >>> from eye_vision.deblur.grid import Grid
        >>> Grid(1, 4, pad=(0, 2), axes=(-1,), workers=1).pad_frame(np.array([[[1, 2, 3, 4]]]))[0, 0].tolist()
        [2.0, 1.0, 1.0, 2.0, 3.0, 4.0, 4.0, 3.0]
        """
        (r0, c0), (rows, cols) = self.offset, self.shape
        r1, c1 = rows - self.rows - r0, cols - self.cols - c0
        if max(r0, r1) > self.rows or max(c0, c1) > self.cols:   # wider than one flipped copy
            widths = ((0, 0), (r0, r1), (c0, c1))
            return np.pad(np.asarray(stack, dtype=dtype), widths, mode="symmetric")
        out = np.empty((stack.shape[0], rows, cols), dtype=dtype)
        out[:, r0:r0 + self.rows, c0:c0 + self.cols] = stack
        body = slice(r0, r0 + self.rows)
        if c0:
            out[:, body, :c0] = out[:, body, 2 * c0 - 1:c0 - 1:-1]
        if c1:
            out[:, body, c0 + self.cols:] = out[:, body, c0 + self.cols - 1:c0 + self.cols - 1 - c1:-1]
        if r0:
            out[:, :r0] = out[:, 2 * r0 - 1:r0 - 1:-1]
        if r1:
            out[:, r0 + self.rows:] = out[:, r0 + self.rows - 1:r0 + self.rows - 1 - r1:-1]
        return out

    def crop(self, stack: np.ndarray) -> np.ndarray:
        """The frame region of a padded stack.

        Examples
        --------
        >>> import numpy as np
        >>> from eye_vision.deblur.grid import Grid
        >>> g = Grid(1, 4, pad=(0, 2), axes=(-1,), workers=1)
        >>> g.crop(g.pad_frame(np.array([[[1, 2, 3, 4]]])))[0, 0].tolist()
        [1.0, 2.0, 3.0, 4.0]
        """
        r0, c0 = self.offset
        return stack[:, r0:r0 + self.rows, c0:c0 + self.cols]

    def forward(self, stack: np.ndarray) -> np.ndarray:
        """Real FFT over the transformed axes.

        Examples
        --------
        >>> import numpy as np
        >>> from eye_vision.deblur.grid import Grid
        >>> Grid(2, 8, pad=(0, 0), axes=(-1,), workers=1).forward(np.ones((1, 2, 8), np.float32)).shape
        (1, 2, 5)
        """
        return sfft.rfftn(stack, axes=self.axes, workers=self.workers)

    def inverse(self, spectrum: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`forward` (real output of the padded shape).

        Examples
        --------
        >>> import numpy as np
        >>> from eye_vision.deblur.grid import Grid
        >>> g = Grid(2, 8, pad=(0, 0), axes=(-1,), workers=1)
        >>> g.inverse(g.forward(np.ones((1, 2, 8), np.float32))).round(6).max()
        np.float32(1.0)
        """
        return sfft.irfftn(spectrum, s=self.fft_lengths, axes=self.axes, workers=self.workers)

    def transfer(self, kernel: np.ndarray) -> np.ndarray:
        """Transfer function (OTF) of a convolution kernel centred at ``shape // 2``.

        Broadcasts against :meth:`forward` of a ``(C, rows, cols)`` stack; complex64.

        Examples
        --------
        >>> import numpy as np
        >>> from eye_vision.deblur.grid import Grid
        >>> delta = np.zeros((3, 3)); delta[1, 1] = 1.0               # the identity kernel
        >>> np.abs(Grid(4, 4, pad=(0, 0), axes=(-2, -1), workers=1).transfer(delta)).round(6).tolist()
        [[[1.0, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0]]]
        """
        rows, cols = self.shape
        kr, kc = kernel.shape
        if self.axes == (-1,):
            impulse = np.zeros((1, cols))
            impulse[0, (np.arange(kc) - kc // 2) % cols] = kernel[kr // 2]
        elif self.axes == (-2,):
            impulse = np.zeros((rows, 1))
            impulse[(np.arange(kr) - kr // 2) % rows, 0] = kernel[:, kc // 2]
        else:
            impulse = np.zeros((rows, cols))
            impulse[np.ix_((np.arange(kr) - kr // 2) % rows, (np.arange(kc) - kc // 2) % cols)] = kernel
        otf = sfft.rfftn(impulse, axes=self.axes).astype(np.complex64)
        return otf[np.newaxis]
