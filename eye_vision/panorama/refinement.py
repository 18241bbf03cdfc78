"""Correcting the model's placements by registration where neighbours overlap (§5.3, §5.5).

The prediction plant may differ from the true one (frequency error, amplitude-dependent
frequency) or a disturbance may hit, so a predicted orientation can be off.  Each frame
after the first is projected at its predicted orientation, its overlap with the previous
(already corrected) frame is registered by phase correlation searched only inside the
band the model's uncertainty allows (:mod:`~eye_vision.panorama.registration`), and the
canvas shift is turned into an angle correction through the canvas Jacobian.  Where the
overlap is too small, carries no texture, or the correlation peak is not significant, the
prediction is kept.  Corrections chain from the first frame, which anchors the panorama.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from eye_vision.camera import Camera
from eye_vision.panorama.arguments import band_values
from eye_vision.panorama.compositor import Tile, warp_tile
from eye_vision.panorama.placement import Placement, placements_from_model
from eye_vision.panorama.projection import Canvas
from eye_vision.panorama.registration import band_limited_shift
from qcontrol.plant import Plant
from qcontrol.simulate import Command

__all__ = ["RefinementStep", "model_band_deg", "refine_placements"]

_MIN_SIGNIFICANCE = 12.0   # correlation peak, in standard deviations of the surface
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
    if not set(axes) <= {"pan", "tilt"} or not axes:
        raise ValueError(f"axes={axes!r} must be a non-empty subset of ('pan', 'tilt')")
    columns = [i for i, name in enumerate(("pan", "tilt")) if name in axes]
    warper = canvas.warper()
    greys = [_grey(f) for f in frames]
    placed = [predicted[0]]
    steps = [RefinementStep(0, False, "first frame: the anchor")]
    previous = warp_tile(greys[0], predicted[0], camera, canvas, warper)
    for i in range(1, n):
        guess = predicted[i]
        tile = warp_tile(greys[i], guess, camera, canvas, warper)
        found = None if previous is None or tile is None else _overlap(previous, tile)
        share = 0.0 if found is None else float(found[2].sum()) / float((tile.mask > 0).sum())
        keep = None
        if share < min_overlap:
            keep = f"overlap {share:.0%} < {min_overlap:.0%}"
        else:
            ref, mov, joint = _central(*found)
            if min(_texture(ref, joint), _texture(mov, joint)) < _MIN_TEXTURE * value_range:
                keep = "textureless overlap"
        if keep is None:
            jac = canvas.jacobian(guess, camera)[:, columns]            # (x, y) per degree
            reach = np.abs(jac) @ np.full(len(columns), bands[i])      # band in canvas px
            result = band_limited_shift(ref, mov, max_shift=(reach[1], reach[0]),
                                        weight=joint.astype(np.float32), upsample=10)
            if result.significance < _MIN_SIGNIFICANCE:
                keep = f"weak correlation peak ({result.significance:.1f} sigma)"
            else:
                # the tile's content sits `shift` away from the reference: move it back
                move_xy = -np.array([result.shift[1], result.shift[0]])
                delta, *_ = np.linalg.lstsq(jac, move_xy, rcond=None)
                if np.any(np.abs(delta) > bands[i]):
                    keep = "correction outside the band"
                else:
                    correction = [0.0, 0.0]
                    for k, value in zip(columns, delta, strict=True):
                        correction[k] = float(value)
                    guess = guess.moved(*correction)
                    steps.append(RefinementStep(i, True, "corrected", share, result.shift,
                                                (correction[0], correction[1])))
                    tile = warp_tile(greys[i], guess, camera, canvas, warper)
        if keep is not None:
            steps.append(RefinementStep(i, False, keep, share))
        placed.append(guess)
        previous = tile
    return tuple(placed), tuple(steps)
