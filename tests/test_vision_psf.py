"""PSF from the command timeline: brute-force splat, layout, conventions, 2-D paths."""

import math

import numpy as np
import pytest
from vision_splat import bilinear_splat

import eye_vision as ev
import qcontrol as qc

PLANT = qc.Plant.thesis()
CAMERA = ev.Camera(640, 480, 694.0)
FRAME = 1 / 30


def _brute_force(plant, timeline, window, camera, axes=("pan",), n=400_000):
    """Splat the exact path at n uniformly spaced midpoints (independent of eye_vision.motion)."""
    t = window[0] + (np.arange(n) + 0.5) * (window[1] - window[0]) / n
    shift = {}
    for axis, (p, tl) in zip(axes, ((plant, timeline),) if len(axes) == 1 else timeline, strict=True):
        rotation = np.radians(qc.simulate(p, tl, t) - float(qc.simulate(p, tl, window[0])))
        shift[axis] = -camera.focal_length_px * np.tan(rotation)      # eq 20
    return bilinear_splat(shift.get("tilt", np.zeros(n)), shift.get("pan", np.zeros(n)))


@pytest.mark.parametrize("timeline", [qc.Timeline.step(0, 4), qc.saccade(PLANT, 0, 4),
                                      qc.Timeline.step(4, 1)], ids=["step", "saccade", "down"])
@pytest.mark.parametrize("start", [0.002, 0.02])
def test_psf_matches_brute_force_splat(timeline, start):
    window = (start, start + FRAME)
    k = ev.psf_from_timeline(PLANT, timeline, window, CAMERA)
    expected, spill = _brute_force(PLANT, timeline, window, CAMERA)
    assert spill == pytest.approx(0.0, abs=1e-12)           # nothing fell outside the (2q+1)² layout
    assert k.shape == expected.shape
    assert np.abs(k - expected).max() <= 1e-6


def test_layout_centre_and_mass_convention():
    window = (0.002, 0.002 + FRAME)
    k = ev.psf_from_timeline(PLANT, qc.Timeline.step(0, 4), window, CAMERA)
    q = k.shape[0] // 2
    assert k.dtype == np.float64 and k.shape[0] == k.shape[1] == 2 * q + 1
    assert k.sum() == pytest.approx(1.0, abs=1e-12)
    path = ev.exposure_path(PLANT, qc.Timeline.step(0, 4), window, CAMERA)
    assert q == math.ceil(np.abs(path.shift_cols).max())          # size from the motion (eq 21)
    assert k[q, q] > 0 and np.all(k[q, q + 1:] == 0)              # start at the centre; pan > 0 -> left
    assert np.all(np.delete(k, q, axis=0) == 0)                   # pure pan: one row
    rows, cols = ev.psf_centroid(k)
    assert rows == 0 and cols < -q / 2
    back = ev.psf_from_timeline(PLANT, qc.Timeline.step(4, 0), window, CAMERA)
    assert ev.psf_centroid(back)[1] > 0                           # negative pan -> right
    tilt = ev.psf_from_timeline(PLANT, qc.Timeline.step(0, 4), window, CAMERA, axis="tilt")
    np.testing.assert_allclose(tilt, k.T, atol=1e-15)             # positive tilt -> mass above


def test_two_dimensional_path_matches_brute_force():
    window = (0.004, 0.004 + FRAME)
    pan_tl, tilt_tl = qc.Timeline.step(0, 3), qc.saccade(PLANT, 0, 2)
    pan = ev.exposure_path(PLANT, pan_tl, window, CAMERA)
    tilt = ev.exposure_path(PLANT, tilt_tl, window, CAMERA, axis="tilt")
    k = ev.psf_from_path(pan.combine(tilt))
    expected, _ = _brute_force(PLANT, [(PLANT, pan_tl), (PLANT, tilt_tl)], window, CAMERA,
                               axes=("pan", "tilt"))
    assert k.shape == expected.shape
    assert np.abs(k - expected).max() <= 1e-6
    rows, cols = ev.psf_centroid(k)
    assert rows < -1 and cols < -1
    assert np.count_nonzero(k.any(axis=1)) > 3 and np.count_nonzero(k.any(axis=0)) > 3


def test_still_exposure_is_a_delta():
    settled = (0.5, 0.5 + FRAME)
    k = ev.psf_from_timeline(PLANT, qc.saccade(PLANT, 0, 4), settled, CAMERA)
    assert k.shape == (1, 1) and k[0, 0] == 1.0


def test_exposure_path_samples_the_motion_and_is_read_only():
    tl = qc.Timeline.step(0, 4)
    long = ev.exposure_path(PLANT, tl, (0.6, 1.6), CAMERA)          # settled: few samples
    fast = ev.exposure_path(PLANT, tl, (0.0, FRAME), CAMERA)
    assert long.times.size < 200 < fast.times.size
    for path, window in ((long, (0.6, 1.6)), (fast, (0.0, FRAME))):
        assert path.times[0] == window[0] and path.times[-1] == pytest.approx(window[1], abs=1e-15)
        assert path.pan_deg[0] == pytest.approx(float(qc.simulate(PLANT, tl, window[0])), abs=1e-12)
        assert path.shift_cols[0] == 0.0 and path.weights.sum() == pytest.approx(1.0)
        assert np.abs(np.diff(path.shift_cols)).max() <= 0.02 * 1.05
        for name in ("times", "weights", "pan_deg", "tilt_deg", "shift_rows", "shift_cols"):
            with pytest.raises(ValueError, match="read-only"):
                getattr(path, name)[0] = 1.0
    with pytest.raises(ValueError, match="samples"):
        ev.exposure_path(PLANT, tl, (0.0, 0.01), CAMERA, samples=1)
    with pytest.raises(ValueError, match="windows must match"):
        fast.combine(ev.exposure_path(PLANT, tl, (0.6, 1.6), CAMERA, axis="tilt"))
    with pytest.raises(ValueError, match="one pan and one tilt path, got 'pan' and 'pan'"):
        fast.combine(fast)                                        # one mechanism counted twice
    tilt = ev.exposure_path(PLANT, tl, (0.0, FRAME), CAMERA, axis="tilt")
    with pytest.raises(ValueError, match="got 'both' and 'tilt'"):
        fast.combine(tilt).combine(tilt)
    with pytest.raises(ValueError, match="pan_deg / tilt_deg"):
        _ = fast.combine(ev.exposure_path(PLANT, tl, (0.0, FRAME), CAMERA, axis="tilt")).angles_deg


@pytest.mark.parametrize("kernel, match", [(np.ones((2, 2)), "odd"), (np.ones((3, 3, 1)), "odd"),
                                           (np.zeros((3, 3)), "sum")])
def test_centroid_rejects_bad_kernels(kernel, match):
    with pytest.raises(ValueError, match=match):
        ev.psf_centroid(kernel)


def test_kernel_size_and_sampling_are_bounded_with_a_clear_error():
    tl = qc.Timeline.step(0, 4)
    huge = ev.Camera(640, 480, 5e5)            # a focal length typo: ~1.5e4 px of blur
    with pytest.raises(ValueError, match=r"needs .* samples .* more than the limit of 200000") as info:
        ev.psf_from_timeline(PLANT, tl, (0.0, FRAME), huge)
    assert "\n" not in str(info.value)
    with pytest.raises(ValueError, match=r"needs .* samples"):  # never truncated to a part of the window
        ev.exposure_path(PLANT, tl, (0.0, 1e9), CAMERA)
    # coarse sampling that fits the sample guard still meets the kernel bound, which names the size
    path = ev.exposure_path(PLANT, tl, (0.0, FRAME), ev.Camera(640, 480, 2e4), max_step_px=1.0)
    with pytest.raises(ValueError, match=r"kernel would be \d+x\d+ px .* limit of 2049 px per side"):
        ev.psf_from_path(path)
    assert ev.psf_from_timeline(PLANT, tl, (0.0, FRAME), CAMERA).shape[0] <= ev.psf.MAX_KERNEL_SIDE

