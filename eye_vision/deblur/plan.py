"""Reusable deconvolution plans: one PSF, one frame size, transfer functions precomputed.

``deconvolution_plan(psf, frame_shape, method=...)`` validates once, builds the padded
FFT grid and the method's transfer functions, and returns a :class:`DeblurPlan`; calling
the plan on a frame only pads, transforms, applies and crops.  A video stream builds one
plan and applies it per frame; :func:`deblur` does the same through a small LRU cache of
plans keyed by the PSF bytes, the frame shape and the options (a pure constructor under
``functools.lru_cache``, no other state).

Colour is one stacked problem (§4.2.3, Fig 50): the kernel is the same for every channel,
so one plan and one set of transfer functions serve all of them; the channels are stacked
on a leading axis and go through the transforms in blocks that stay in the CPU cache (the
thesis batched them to save GPU launches; on a CPU a whole VGA colour stack — 4 MB of
float32 plus its spectrum — falls out of cache and ran 2× slower than blocks of one plane
in benchmarks/bench_deblur.py's setting).
"""

from __future__ import annotations

import functools
import inspect
import math
from dataclasses import dataclass

import numpy as np

from eye_vision.camera import Camera
from eye_vision.deblur.checks import check_frame, check_psf, frame_geometry
from eye_vision.deblur.grid import Grid, kernel_axes, kernel_extent
from eye_vision.deblur.rectify import Rectifier
from eye_vision.deblur.richardson_lucy import RichardsonLucySolver
from eye_vision.deblur.sparse import SparseSolver
from eye_vision.deblur.wiener import WienerSolver

__all__ = ["METHODS", "DeblurPlan", "deblur", "deconvolution_plan"]

#: the cylinder maps of a camera, shared by every plan for it: a panorama builds one plan per
#: frame (each frame has its own PSF) and the maps, read-only, cost more than the plan itself
_rectifier = functools.lru_cache(maxsize=8)(Rectifier.build)

_SOLVERS = {"wiener": WienerSolver, "richardson_lucy": RichardsonLucySolver, "sparse": SparseSolver}
METHODS = tuple(_SOLVERS)

# Mirror padding per side as a multiple of the kernel's extent k on each blurred axis.
# Eqs 33–34 give k (Wiener) and k·n_RL (RL).  Measured on rendered frames (docs/vision.md,
# benchmarks/bench_deblur.py): RL and the sparse method estimate the pad (masked boundary)
# and need only k (k/2 left the band 1.0–1.1 dB behind the interior); Wiener's gain keeps
# rising up to about 4k (+0.2 to +2.2 dB over k), then saturates.
_PAD_FACTOR = {"wiener": 4.0, "richardson_lucy": 1.0, "sparse": 1.0}


_CACHE_BYTES = 2 << 20   # a padded float32 block this small stays in the L2/L3 cache
_SPARSE_MIN_PAD = 8   # a few mirrored rows/cols keep the periodic seam's false gradient off the frame


def _default_pad(method: str, extent: tuple[int, int]) -> tuple[int, int]:
    factor = _PAD_FACTOR[method]
    return tuple(int(math.ceil(factor * k)) if k > 1 else 0 for k in extent)


def _resolve_pad(pad, method: str, extent: tuple[int, int]) -> tuple[int, int]:
    if isinstance(pad, str):
        if pad != "auto":
            raise ValueError(f"pad={pad!r} must be 'auto', an integer or (rows, cols)")
        return _default_pad(method, extent)
    values = (pad, pad) if np.isscalar(pad) else tuple(pad)
    if len(values) != 2 or any(isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0
                               for v in values):
        raise ValueError(f"pad={pad!r} must be 'auto', an integer >= 0 or (rows, cols)")
    return (int(values[0]), int(values[1]))


@dataclass(frozen=True, eq=False)
class DeblurPlan:
    """Deconvolution of frames of one shape by one PSF (build once, apply per frame).

    Attributes
    ----------
    psf : ndarray
        The kernel, normalised to sum 1 (read-only).
    frame_shape : tuple
        ``(rows, cols)`` or ``(rows, cols, channels)`` of the frames it accepts.
    method : str
        ``"wiener"``, ``"richardson_lucy"`` or ``"sparse"``.
    options : tuple
        The method's options as sorted ``(name, value)`` pairs.
    grid : Grid
        Padding, FFT size and transformed axes.

    Examples
    --------
    >>> import numpy as np, eye_vision as ev
    >>> psf = np.zeros((9, 9)); psf[4, :5] = 0.2
    >>> plan = ev.deconvolution_plan(psf, (48, 64), method="wiener", nsr=1e-3)
    >>> plan.grid.axes, plan.grid.pad
    ((-1,), (0, 20))
    >>> frame = np.random.default_rng(0).random((48, 64)).astype(np.float32)
    >>> plan(frame).shape, plan(frame).dtype
    ((48, 64), dtype('float32'))
    """

    psf: np.ndarray
    frame_shape: tuple[int, ...]
    method: str
    options: tuple
    grid: Grid
    solver: object
    rectifier: Rectifier | None = None

    @property
    def channel_block(self) -> int:
        """Channels per transform call: as many as keep a padded block within ~2 MB."""
        rows, cols = self.grid.shape
        return max(1, int(_CACHE_BYTES // (4 * rows * cols)))

    def __call__(self, image: np.ndarray) -> np.ndarray:
        """Deblur one frame; same shape and dtype as ``image`` (floats clipped to its range)."""
        return self._apply(check_frame(image, self.psf.shape))

    def _apply(self, image: np.ndarray) -> np.ndarray:
        """:meth:`__call__` for a frame that already passed :func:`check_frame`."""
        if image.shape != self.frame_shape:
            rows, cols, channels = frame_geometry(image.shape)
            if (rows, cols) == self.frame_shape[:2]:
                raise ValueError(f"image has {channels or 'no'} channels, the plan was built for "
                                 f"{self.frame_shape[2] if len(self.frame_shape) == 3 else 'none'}")
            raise ValueError(f"image shape {image.shape} differs from the plan's frame_shape "
                             f"{self.frame_shape}")
        integer = np.issubdtype(image.dtype, np.integer)
        low, high = (np.iinfo(image.dtype).min, np.iinfo(image.dtype).max) if integer else (
            float(image.min()), float(image.max()))
        if self.method == "richardson_lucy" and low < 0 and float(image.min()) < 0:
            raise ValueError(f"image minimum {float(image.min())!r} < 0: Richardson-Lucy needs "
                             "non-negative intensities")
        # Wiener is linear in the intensity: it runs on the raw values. The sparse prior (|∇x|^α)
        # is not homogeneous, and RL is not in float32 (absolute floor, overflow at 16-bit scale):
        # they are for a frame whose peak is 1, so the
        # frame is divided by its own peak and the result multiplied back — deblur(k·x) = k·deblur(x)
        # for every method, whatever the units (uint8, uint16, floats in 0..1 or 0..4095)
        scale = 1.0
        if not self.solver.scale_invariant:
            peak = float(np.max(np.abs(image)))
            scale = 1.0 / peak if peak > 0 else 1.0
        planes = image[np.newaxis] if image.ndim == 2 else np.moveaxis(image, -1, 0)
        out = np.empty(image.shape, dtype=image.dtype)
        target = out[np.newaxis] if image.ndim == 2 else np.moveaxis(out, -1, 0)
        grid, block = self.grid, self.channel_block
        state = self.solver.prepare(planes, scale)   # per-frame state (Wiener's automatic NSR)
        rectifier = self.rectifier
        for first in range(0, planes.shape[0], block):
            # channels first, contiguous, float32: a stacked problem for every transform (Fig 50)
            chunk = planes[first:first + block]
            if rectifier is not None:   # onto the cylinder, where the kernel is exact everywhere
                chunk = np.stack([rectifier.to_cylinder(p.astype(np.float32)) for p in chunk])
                np.clip(chunk, low, high, out=chunk)   # no bicubic overshoot (RL needs B >= 0)
            padded = grid.pad_frame(chunk)
            if scale != 1.0:
                padded *= np.float32(scale)
            result = grid.crop(self.solver(padded, state))
            if rectifier is not None:
                result = np.stack([rectifier.from_cylinder(np.ascontiguousarray(p)) for p in result])
            if scale != 1.0:
                result *= np.float32(1.0 / scale)
            if integer:
                np.rint(result, out=result)
            target[first:first + block] = np.clip(result, low, high, out=result)
        return out


def deconvolution_plan(psf: np.ndarray, frame_shape: tuple[int, ...], *, method: str = "wiener",
                       pad: int | tuple[int, int] | str = "auto", workers: int = -1,
                       camera: Camera | None = None, axis: str = "pan", **options) -> DeblurPlan:
    """Build a :class:`DeblurPlan` for ``psf`` and frames of ``frame_shape``.

    Parameters
    ----------
    psf : (M, N) ndarray
        Convolution kernel, centre pixel ``(M // 2, N // 2)`` = exposure start; normalised here.
    frame_shape : tuple
        ``(rows, cols)`` or ``(rows, cols, channels)``.
    method : {"wiener", "richardson_lucy", "sparse"}
        Wiener (eqs 25–27; options ``nsr`` = float or ``"auto"``, ``regularization`` =
        ``"identity"`` or ``"laplacian"``, ``boundary`` = ``"mirror"`` or ``"taper"``),
        Richardson–Lucy (eq 13; ``iterations`` = 10, ``start`` = ``"blurry"`` or ``"flat"``,
        ``boundary`` = ``"masked"`` or ``"mirror"``) or the sparse-gradient prior
        (Krishnan & Fergus 2009; ``weight``, ``alpha``, ``inner``, ``mu_ratio``,
        ``beta_min``, ``beta_rate``, ``beta_max``; see
        :class:`~eye_vision.deblur.sparse.SparseSolver`).
    pad : "auto", int or (rows, cols)
        Mirror padding per side (§5.2.2); ``"auto"`` is the measured default.
    workers : int
        ``scipy.fft`` threads (-1: all CPUs).
    camera, axis : Camera or None, {"pan", "tilt"}
        With a camera (of the frame's size), deconvolve on the cylinder around the rotation
        axis (:class:`~eye_vision.deblur.rectify.Rectifier`), where a rotation is the same
        shift for every pixel — eq 20's centre kernel then fits the whole frame, not only
        its centre (beyond the thesis; +0.4 to +4.9 dB on the rendered frames, docs/vision.md).

    Examples
    --------
    >>> import numpy as np, eye_vision as ev
    >>> psf = np.zeros((5, 5)); psf[2, :3] = 1 / 3
    >>> ev.deconvolution_plan(psf, (40, 50, 3), method="richardson_lucy", iterations=4).options
    (('iterations', 4),)
    """
    if method not in METHODS:
        raise ValueError(f"method={method!r} must be one of {', '.join(METHODS)}")
    kernel = check_psf(psf)
    shape = tuple(int(v) for v in frame_shape)
    rows, cols, _ = frame_geometry(shape, "frame_shape")
    rectifier = None
    if camera is not None:
        if not isinstance(camera, Camera):
            raise TypeError(f"camera={type(camera).__name__} must be an eye_vision.Camera or None")
        if (camera.height, camera.width) != (rows, cols):
            raise ValueError(f"camera is {camera.height}x{camera.width} (rows x cols), the frames "
                             f"{rows}x{cols}")
        rectifier = _rectifier(camera, axis)
        rows, cols = rectifier.shape
    elif axis not in ("pan", "tilt"):
        raise ValueError(f"axis={axis!r} must be 'pan' or 'tilt'")
    if kernel.shape[0] > rows or kernel.shape[1] > cols:
        raise ValueError(f"psf shape {kernel.shape} is larger than the frame ({rows}, {cols})")
    axes = (-2, -1) if method == "sparse" else kernel_axes(kernel)   # the prior couples both axes
    pads = _resolve_pad(pad, method, kernel_extent(kernel))
    if method == "sparse" and isinstance(pad, str):
        pads = tuple(max(p, _SPARSE_MIN_PAD) for p in pads)
    grid = Grid(rows, cols, pad=pads, axes=axes, workers=workers)
    builder = _SOLVERS[method].build
    unknown = set(options) - (set(inspect.signature(builder).parameters) - {"grid", "kernel"})
    if unknown:
        raise TypeError(f"unknown option(s) {sorted(unknown)} for method={method!r}")
    solver = builder(grid, kernel, **options)
    kernel.setflags(write=False)
    return DeblurPlan(kernel, shape, method, tuple(sorted(options.items())), grid, solver, rectifier)


@functools.lru_cache(maxsize=8)
def _cached_plan(psf_bytes: bytes, psf_shape: tuple[int, int], frame_shape: tuple[int, ...],
                 method: str, pad, workers: int, camera: Camera | None, axis: str,
                 options: tuple) -> DeblurPlan:
    psf = np.frombuffer(psf_bytes, dtype=np.float64).reshape(psf_shape)
    return deconvolution_plan(psf, frame_shape, method=method, pad=pad, workers=workers,
                              camera=camera, axis=axis, **dict(options))


def deblur(image: np.ndarray, psf: np.ndarray, *, method: str = "wiener",
           pad: int | tuple[int, int] | str = "auto", workers: int = -1,
           camera: Camera | None = None, axis: str = "pan", **options) -> np.ndarray:
    """Non-blind deconvolution of ``image`` by ``psf`` (a plan from a small cache).

    Parameters
    ----------
    image : (rows, cols[, channels]) ndarray
        Integer or floating frame, in any units (the output is in the same ones).
    psf : (M, N) ndarray
        Kernel (see :func:`deconvolution_plan`); one kernel for every channel.
    method, pad, workers, camera, axis, **options
        As :func:`deconvolution_plan` (``camera=``: deconvolve on the rotation's cylinder).

    Returns
    -------
    ndarray, same shape and dtype as ``image``; floats are clipped to the input's range.

    Examples
    --------
    >>> import numpy as np, scipy.signal, eye_vision as ev
    >>> rng = np.random.default_rng(0)
    >>> sharp = scipy.ndimage.gaussian_filter(rng.random((64, 80)), 2)
    >>> psf = np.zeros((9, 9)); psf[4, :5] = 0.2                 # 5-px pan smear
    >>> blurry = scipy.ndimage.convolve(sharp, psf, mode="reflect")
    >>> for method in ("wiener", "richardson_lucy", "sparse"):
    ...     out = ev.deblur(blurry, psf, method=method)
    ...     print(method, bool(np.abs(out - sharp).mean() < 0.6 * np.abs(blurry - sharp).mean()))
    wiener True
    richardson_lucy True
    sparse True
    """
    kernel = check_psf(psf)
    image = check_frame(image, kernel.shape)
    pad_key = pad if isinstance(pad, str) or np.isscalar(pad) else tuple(int(v) for v in pad)
    try:
        key = tuple(sorted(options.items()))
        hash(key)
    except TypeError:
        raise TypeError(f"options {sorted(options)} must be hashable values") from None
    if camera is not None and not isinstance(camera, Camera):
        raise TypeError(f"camera={type(camera).__name__} must be an eye_vision.Camera or None")
    plan = _cached_plan(kernel.tobytes(), kernel.shape, image.shape, method, pad_key, workers, camera,
                        axis, key)
    return plan._apply(image)   # checked once, above
