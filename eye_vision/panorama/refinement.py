"""Correcting the model's placements by registration where neighbours overlap (§5.3, §5.5).

The prediction plant may differ from the true one (frequency error, amplitude-dependent
frequency) or a disturbance may hit, so a predicted orientation can be off.  Each frame
after the first is projected at its predicted orientation, its overlap with the previous
(already corrected) frame is registered by phase correlation searched only inside the
band the model's uncertainty allows (:mod:`~eye_vision.panorama.registration`), and the
canvas shift is turned into an angle correction through the canvas Jacobian.  Where the
overlap is too small, carries no texture, the correlation peak does not stand above what
the surface's noise reaches by chance among the shifts searched, or the correction would
lower the overlap's normalised cross-correlation, the prediction is kept
(:func:`register_frame`).  Corrections chain from the first frame, which anchors the panorama.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from eye_vision.camera import Camera
from eye_vision.panorama.arguments import band_values
from eye_vision.panorama.placement import Placement, placements_from_model
from eye_vision.panorama.projection import Canvas
from eye_vision.panorama.registration import band_limited_shift, chance_level
from eye_vision.panorama.warping import Tile, warp_tile
from qcontrol.plant import Plant
from qcontrol.simulate import Command

__all__ = ["RefinementStep", "model_band_deg", "movable_columns", "refine_placements", "register_frame"]

_NCC_SLACK = 1e-3          # a correction may not lower the overlap's NCC by more (resampling noise)
_MIN_TEXTURE = 2e-3        # mean gradient magnitude / value range
_MAX_PATCH = (256, 320)    # registration window (rows, cols) cut from the overlap's centre


@dataclass(frozen=True)
class RefinementStep:
    """What refinement did to one frame.

    Attributes
    ----------
    index : int
        Frame index.
    accepted : bool
        Whether the registration replaced the prediction.
    reason : str
        ``"corrected"`` or why the prediction was kept.
    overlap : float
        Fraction of the frame's canvas footprint shared with the previous frame.
    shift_px : (float, float)
        Measured ``(rows, cols)`` canvas misplacement of the prediction (0 if none).
    correction_deg : (float, float)
        ``(pan, tilt)`` correction applied.
    ncc : (float, float)
        Normalised cross-correlation of the overlap before and after the correction
        (``nan`` where no correction was tried).

    Examples
    --------
    >>> from eye_vision.panorama.refinement import RefinementStep
    >>> RefinementStep(3, False, "textureless overlap", overlap=0.4).accepted
    False
    """

    index: int
    accepted: bool
    reason: str
    overlap: float = 0.0
    shift_px: tuple[float, float] = (0.0, 0.0)
    correction_deg: tuple[float, float] = (0.0, 0.0)
    ncc: tuple[float, float] = (float("nan"), float("nan"))


def model_band_deg(plant: Plant, timeline: Command, exposures, camera: Camera, *, anchor: str = "start",
                   axis: str = "pan", frequency_uncertainty: float = 0.05,
                   floor_px: float = 2.0) -> tuple[float, ...]:
    """Per-frame band: how far the placement moves when the natural frequency is off by
    ``±frequency_uncertainty``, plus ``floor_px`` pixels.

    Examples
    --------
    >>> import qcontrol as qc, eye_vision as ev
    >>> from eye_vision.panorama.refinement import model_band_deg
    >>> plant, cam = qc.Plant.thesis(), ev.Camera(640, 480, 554.3)
    >>> band = model_band_deg(plant, qc.Timeline.step(0, 4), [(0.0, 0.01), (0.02, 0.03)], cam)
    >>> round(band[0], 3), band[1] > band[0]       # at t = 0 only the pixel floor
    (0.207, True)
    """
    if not 0 <= frequency_uncertainty < 1:
        raise ValueError(f"frequency_uncertainty={frequency_uncertainty!r} must be in [0, 1)")
    base = placements_from_model(plant, timeline, exposures, camera, anchor=anchor, axis=axis)
    spread = np.zeros(len(base))
    for factor in (1 - frequency_uncertainty, 1 + frequency_uncertainty):
        changes = {"natural_frequency_hz": plant.natural_frequency_hz * factor}
        if plant.large_stroke_frequency_hz is not None:
            changes["large_stroke_frequency_hz"] = plant.large_stroke_frequency_hz * factor
        other = placements_from_model(plant.replace(**changes), timeline, exposures, camera,
                                      anchor=anchor, axis=axis)
        spread = np.maximum(spread, [abs(a.pan_deg - b.pan_deg) + abs(a.tilt_deg - b.tilt_deg)
                                     for a, b in zip(base, other, strict=True)])
    return tuple(float(s) + floor_px / camera.pixels_per_degree() for s in spread)


def _grey(frame: np.ndarray) -> np.ndarray:
    image = frame.astype(np.float32)
    if image.ndim == 3:
        image = image[..., 0] if image.shape[2] == 1 else image @ np.float32([0.299, 0.587, 0.114])
    return np.ascontiguousarray(image)


def _overlap(a: Tile, b: Tile):
    """Common canvas rectangle of two tiles, their patches there and the joint mask."""
    x0, y0 = max(a.corner[0], b.corner[0]), max(a.corner[1], b.corner[1])
    x1 = min(a.corner[0] + a.mask.shape[1], b.corner[0] + b.mask.shape[1])
    y1 = min(a.corner[1] + a.mask.shape[0], b.corner[1] + b.mask.shape[0])
    if x1 <= x0 or y1 <= y0:
        return None

    def cut(t: Tile, array: np.ndarray) -> np.ndarray:
        return array[y0 - t.corner[1]:y1 - t.corner[1], x0 - t.corner[0]:x1 - t.corner[0]]

    joint = (cut(a, a.mask) > 0) & (cut(b, b.mask) > 0)
    return cut(a, a.image), cut(b, b.image), joint


def _central(ref: np.ndarray, mov: np.ndarray, joint: np.ndarray):
    """The overlap's central window of at most ``_MAX_PATCH`` (the FFTs' cost)."""
    r0 = max(0, (joint.shape[0] - _MAX_PATCH[0]) // 2)
    c0 = max(0, (joint.shape[1] - _MAX_PATCH[1]) // 2)
    window = (slice(r0, r0 + _MAX_PATCH[0]), slice(c0, c0 + _MAX_PATCH[1]))
    return ref[window], mov[window], joint[window]


def _texture(patch: np.ndarray, joint: np.ndarray) -> float:
    gr, gc = np.gradient(patch)
    return float(np.hypot(gr, gc)[joint].mean())


def refine_placements(frames: Sequence[np.ndarray], predicted: Sequence[Placement], camera: Camera,
                      canvas: Canvas, *, band_deg: float | Sequence[float],
                      axes: Sequence[str] = ("pan", "tilt"), min_overlap: float = 0.1,
                      value_range: float = 1.0
                      ) -> tuple[tuple[Placement, ...], tuple[RefinementStep, ...]]:
    """Registration-corrected placements and a :class:`RefinementStep` per frame.

    Parameters
    ----------
    frames : sequence of ndarray
        The frames (grey or colour; registered in grey).
    predicted : sequence of Placement
        The model's orientations.
    camera, canvas
        Geometry of the projection.
    band_deg : float or sequence of float
        Largest correction believed, per frame (degrees, along each movable axis).
    axes : subset of {"pan", "tilt"}
        Which angles may be corrected (a 1-DOF mechanism moves one).
    min_overlap : float
        Smallest shared fraction of a frame's footprint that is registered.
    value_range : float
        Pixel full scale (for the texture test).

    Examples
    --------
    >>> import numpy as np, scipy.ndimage as ndi, eye_vision as ev
    >>> from eye_vision.panorama import Canvas, Placement
    >>> from eye_vision.panorama.refinement import refine_placements
    >>> cam = ev.Camera(96, 72, 100.0)
    >>> scene = ndi.gaussian_filter(np.random.default_rng(0).random((200, 300)), 1.5).astype(np.float32)
    >>> truth = [0.0, 8.0]
    >>> frames = [ev.render_view(scene, cam, a) for a in truth]
    >>> guess = [Placement(0.0), Placement(8.6)]                  # the second is 0.6 deg off
    >>> fixed, steps = refine_placements(frames, guess, cam, Canvas.covering(guess, cam),
    ...                                  band_deg=1.0, axes=("pan",))
    >>> steps[1].reason, round(fixed[1].pan_deg, 2)
    ('corrected', 8.0)
    """
    n = len(frames)
    if len(predicted) != n:
        raise ValueError(f"{n} frames but {len(predicted)} placements")
    bands = np.asarray(band_values(band_deg, n))
    columns = movable_columns(axes)
    warper = canvas.warper()
    greys = [_grey(f) for f in frames]
    placed = [predicted[0]]
    steps = [RefinementStep(0, False, "first frame: the anchor")]
    previous = warp_tile(greys[0], predicted[0], camera, canvas, warper)
    for i in range(1, n):
        guess, previous, step = register_frame(greys[i], predicted[i], previous, camera, canvas, warper,
                                               band_deg=float(bands[i]), columns=columns,
                                               min_overlap=min_overlap, value_range=value_range, index=i)
        placed.append(guess)
        steps.append(step)
    return tuple(placed), tuple(steps)


def movable_columns(axes: Sequence[str]) -> list[int]:
    """Indices (0 pan, 1 tilt) of the angles refinement may correct.

    Examples
    --------
    >>> from eye_vision.panorama.refinement import movable_columns
    >>> movable_columns(("tilt", "pan")), movable_columns(["tilt"])
    ([0, 1], [1])
    """
    if isinstance(axes, str) or not set(axes) <= {"pan", "tilt"} or not axes:
        raise ValueError(f"axes={axes!r} must be a non-empty subset of ('pan', 'tilt')")
    return [i for i, name in enumerate(("pan", "tilt")) if name in axes]


def _ncc(ref: np.ndarray, mov: np.ndarray, joint: np.ndarray) -> float:
    """Normalised cross-correlation of two patches where ``joint`` holds."""
    a, b = ref[joint].astype(np.float64), mov[joint].astype(np.float64)
    a, b = a - a.mean(), b - b.mean()
    return float((a * b).sum() / max(float(np.sqrt((a * a).sum() * (b * b).sum())), 1e-12))


def register_frame(grey: np.ndarray, guess: Placement, reference: Tile | None, camera: Camera, canvas: Canvas,
                   warper, *, band_deg: float, columns: Sequence[int], min_overlap: float = 0.1,
                   value_range: float = 1.0, index: int = 0) -> tuple[Placement, Tile | None, RefinementStep]:
    """One frame's correction against ``reference`` (a grey :class:`Tile` on the canvas: the
    previous frame, or the panorama so far): ``(placement, its grey tile, step)``.

    Accepted only if (1) the frames overlap by ``min_overlap`` and both carry texture, (2)
    the correlation peak inside the band stands above the surface's noise by more than
    chance among the shifts searched (:func:`~eye_vision.panorama.registration.chance_level`),
    (3) the correction lies inside the band and (4) the overlap's normalised
    cross-correlation does not drop after it (a consistency check the peak test cannot
    make).  Otherwise the prediction is kept.

    Examples
    --------
    >>> import numpy as np, scipy.ndimage as ndi, eye_vision as ev
    >>> from eye_vision.panorama import Canvas, Placement, warp_tile
    >>> from eye_vision.panorama.refinement import register_frame
    >>> cam = ev.Camera(96, 72, 100.0)
    >>> scene = ndi.gaussian_filter(np.random.default_rng(0).random((200, 300)), 1.5).astype(np.float32)
    >>> canvas = Canvas.covering([Placement(0.0), Placement(8.0)], cam)
    >>> first = warp_tile(ev.render_view(scene, cam, 0.0), Placement(0.0), cam, canvas, canvas.warper())
    >>> fixed, _, step = register_frame(ev.render_view(scene, cam, 8.0), Placement(8.5), first, cam, canvas,
    ...                                 canvas.warper(), band_deg=1.0, columns=[0], index=1)
    >>> step.reason, round(fixed.pan_deg, 2), step.ncc[1] > step.ncc[0]
    ('corrected', 8.0, True)
    """
    tile = warp_tile(grey, guess, camera, canvas, warper)
    found = None if reference is None or tile is None else _overlap(reference, tile)
    share = 0.0 if found is None else float(found[2].sum()) / float((tile.mask > 0).sum())
    if share < min_overlap:
        return guess, tile, RefinementStep(index, False, f"overlap {share:.0%} < {min_overlap:.0%}", share)
    ref, mov, joint = _central(*found)
    if min(_texture(ref, joint), _texture(mov, joint)) < _MIN_TEXTURE * value_range:
        return guess, tile, RefinementStep(index, False, "textureless overlap", share)
    jac = canvas.jacobian(guess, camera)[:, list(columns)]          # (x, y) per degree
    reach = np.abs(jac) @ np.full(len(columns), band_deg)          # band in canvas px
    result = band_limited_shift(ref, mov, max_shift=(reach[1], reach[0]),
                                weight=joint.astype(np.float32), upsample=10)
    level = chance_level(result.candidates)
    if result.significance < level:
        return guess, tile, RefinementStep(index, False, f"weak correlation peak ({result.significance:.1f} "
                                           f"sigma < {level:.1f} by chance)", share)
    # the tile's content sits `shift` away from the reference: move it back
    move_xy = -np.array([result.shift[1], result.shift[0]])
    delta, *_ = np.linalg.lstsq(jac, move_xy, rcond=None)
    if np.any(np.abs(delta) > band_deg):
        return guess, tile, RefinementStep(index, False, "correction outside the band", share)
    correction = [0.0, 0.0]
    for k, value in zip(columns, delta, strict=True):
        correction[k] = float(value)
    moved = guess.moved(*correction)
    moved_tile = warp_tile(grey, moved, camera, canvas, warper)
    after = None if moved_tile is None else _overlap(reference, moved_tile)
    ncc = (_ncc(*found), -1.0 if after is None or not after[2].any() else _ncc(*after))
    if ncc[1] < ncc[0] - _NCC_SLACK:
        return guess, tile, RefinementStep(index, False, f"overlap NCC drops {ncc[0]:.3f} -> {ncc[1]:.3f}",
                                           share, ncc=ncc)
    return moved, moved_tile, RefinementStep(index, True, "corrected", share, result.shift,
                                             (correction[0], correction[1]), ncc)
