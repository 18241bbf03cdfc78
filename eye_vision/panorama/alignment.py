"""How well a panorama lines up: placement error, measured image shift, and the thesis's
difference metric (eqs 14–15) between panoramas.

* :func:`placement_error_px` — geometric: how far each frame's footprint on the canvas is
  from where the true orientation puts it (mean over the frame's centre and corners);
* :func:`measured_misalignment_px` — from the images: each frame, projected at its
  placement, registered against a reference panorama (sub-pixel phase correlation);
* :func:`panorama_difference` — :func:`eye_vision.quality.difference_value` on the
  largest rectangle both panoramas cover.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np

from eye_vision.camera import Camera
from eye_vision.panorama.placement import Placement
from eye_vision.panorama.projection import Canvas
from eye_vision.panorama.refinement import _grey
from eye_vision.panorama.registration import band_limited_shift, chance_level
from eye_vision.panorama.warping import warp_tile

__all__ = ["common_rectangle", "measured_misalignment_px", "panorama_difference", "placement_error_px"]


def placement_error_px(placements: Sequence[Placement], truth: Sequence[Placement], camera: Camera,
                       canvas: Canvas) -> np.ndarray:
    """Per frame, mean canvas distance (px) of the frame's centre and four corners between
    ``placements`` and ``truth``.

    Examples
    --------
    >>> import eye_vision as ev
    >>> from eye_vision.panorama import Canvas, Placement
    >>> from eye_vision.panorama.alignment import placement_error_px
    >>> cam = ev.Camera(640, 480, 500.0)
    >>> canvas = Canvas("cylindrical", 500.0, (0.0, 0.0), (-400, -300, 800, 600))
    >>> err = placement_error_px([Placement(0.1)], [Placement(0.0)], cam, canvas)
    >>> round(float(err[0]), 3)        # 500 px/rad · 0.1°
    0.873
    """
    if len(placements) != len(truth):
        raise ValueError(f"{len(placements)} placements but {len(truth)} true orientations")
    w, h = camera.width - 1, camera.height - 1
    points = [camera.principal_point, (0, 0), (w, 0), (0, h), (w, h)]
    errors = []
    for p, t in zip(placements, truth, strict=True):
        d = [np.hypot(*np.subtract(canvas.point(p, camera, *q), canvas.point(t, camera, *q)))
             for q in points]
        errors.append(float(np.mean(d)))
    return np.array(errors)


def measured_misalignment_px(frames: Sequence[np.ndarray], placements: Sequence[Placement], camera: Camera,
                             canvas: Canvas, reference: np.ndarray, reference_covered: np.ndarray, *,
                             max_shift_px: float = 10.0) -> np.ndarray:
    """``(n, 2)`` measured ``(rows, cols)`` shift of each projected frame against
    ``reference`` (a panorama on the same canvas), by band-limited phase correlation,
    sub-pixel over the whole ``±max_shift_px`` range.

    A frame whose shift is not found inside the range — the correlation peak there lies on
    its edge or does not beat chance
    (:func:`~eye_vision.panorama.registration.chance_level`): the shift is larger, the
    measure saturated — gets ``nan`` and a :class:`RuntimeWarning` naming it; a frame off
    the canvas gets ``nan``.

    Examples
    --------
    >>> import numpy as np, scipy.ndimage as ndi, eye_vision as ev
    >>> from eye_vision.panorama.alignment import measured_misalignment_px
    >>> cam = ev.Camera(96, 72, 100.0)
    >>> scene = ndi.gaussian_filter(np.random.default_rng(0).random((200, 300)), 1.5).astype(np.float32)
    >>> frames = [ev.render_view(scene, cam, a) for a in (0.0, 6.0)]
    >>> ref = ev.stitch(frames, angles=[0.0, 6.0], camera=cam)
    >>> off = measured_misalignment_px(frames, [ref.placements[0], ref.placements[1].moved(0.3)],
    ...                                cam, ref.canvas, ref.image, ref.covered)
    >>> [round(abs(float(v)), 1) for v in off[:, 1]]     # 0.3° = 0.52 px at f = 100
    [0.0, 0.5]
    """
    warper = canvas.warper()
    ref_grey = _grey(reference)
    shifts, saturated = [], []
    for i, (frame, placement) in enumerate(zip(frames, placements, strict=True)):
        tile = warp_tile(_grey(frame), placement, camera, canvas, warper)
        if tile is None:
            shifts.append((np.nan, np.nan))
            continue
        x, y = tile.corner
        rows, cols = tile.mask.shape
        patch = ref_grey[y:y + rows, x:x + cols]
        joint = (tile.mask > 0) & reference_covered[y:y + rows, x:x + cols]
        result = band_limited_shift(patch, tile.image, max_shift=(max_shift_px, max_shift_px),
                                    weight=joint.astype(np.float32))
        if result.at_edge or result.significance < chance_level(result.candidates):
            saturated.append(i)
            shifts.append((np.nan, np.nan))
        else:
            shifts.append(result.shift)
    if saturated:
        warnings.warn(f"measured_misalignment_px: frame(s) {saturated} shifted by {max_shift_px:g} px "
                      f"or more (no significant peak inside the search range, or one on its edge): "
                      f"reported as nan; pass a larger max_shift_px",
                      RuntimeWarning, stacklevel=2)
    return np.array(shifts, dtype=float)


def common_rectangle(mask: np.ndarray) -> tuple[slice, slice]:
    """A large axis-aligned rectangle inside ``mask`` (rows then columns fully covered).

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.panorama.alignment import common_rectangle
    >>> m = np.zeros((10, 12), bool); m[2:9, 1:10] = True; m[2, 1] = False
    >>> common_rectangle(m)
    (slice(2, 9, None), slice(2, 10, None))
    """
    mask = np.asarray(mask, dtype=bool)
    if not mask.any():
        raise ValueError("the mask covers nothing: no common region")
    rows = np.flatnonzero(mask.mean(axis=1) >= 0.5 * mask.mean(axis=1).max())
    r0, r1 = rows[0], rows[-1] + 1
    while r1 - r0 > 1:
        cols = np.flatnonzero(mask[r0:r1].all(axis=0))
        if cols.size:
            # the longest run of fully covered columns
            breaks = np.flatnonzero(np.diff(cols) > 1)
            starts = np.r_[cols[0], cols[breaks + 1]]
            ends = np.r_[cols[breaks], cols[-1]] + 1
            k = int(np.argmax(ends - starts))
            return slice(int(r0), int(r1)), slice(int(starts[k]), int(ends[k]))
        top, bottom = mask[r0].mean(), mask[r1 - 1].mean()
        if top <= bottom:
            r0 += 1
        else:
            r1 -= 1
    raise ValueError("no rectangle of more than one row is covered by the mask")


def panorama_difference(image: np.ndarray, covered: np.ndarray, reference: np.ndarray,
                        reference_covered: np.ndarray, *, region: tuple[slice, slice] | None = None,
                        trim: float = 0.1, align: bool = True) -> float:
    """Thesis difference value (eqs 14–15, :func:`eye_vision.quality.difference_value`) of
    ``image`` against ``reference`` on the largest rectangle both cover; lower is better.

    Pass ``region`` (e.g. :func:`common_rectangle` of every compared panorama's coverage)
    to score several panoramas on the same pixels; it must lie where both cover.

    Examples
    --------
    >>> import numpy as np
    >>> from eye_vision.panorama.alignment import panorama_difference
    >>> ref = np.tile(np.arange(40, dtype=np.float32), (30, 1))
    >>> everywhere = np.ones((30, 40), bool)
    >>> panorama_difference(ref + 2, everywhere, ref, everywhere, align=False)
    2.0
    """
    from eye_vision.quality import difference_value

    both = np.asarray(covered, bool) & np.asarray(reference_covered, bool)
    if region is None:
        region = common_rectangle(both)
    elif not both[region].all():
        raise ValueError("region must lie where both panoramas cover")
    rows, cols = region
    return difference_value(image[rows, cols], reference[rows, cols], trim=trim, align=align).value
