"""Deconvolution: known-blur round trips, dtype/shape, plans and cache, bad input, scikit-image."""

import numpy as np
import pytest
import scipy.ndimage
import scipy.signal
from vision_splat import renderer_kernel

import eye_vision as ev
from eye_vision.deblur import plan as plan_module


def _sharp(shape=(96, 128), seed=0):
    rng = np.random.default_rng(seed)
    return scipy.ndimage.gaussian_filter(rng.random(shape), 1.5)


def _pan_psf(length=8, size=15):
    psf = np.zeros((size, size))
    q = size // 2
    psf[q, q - length + 1:q + 1] = np.linspace(1.0, 2.0, length)   # start at the centre, mass left
    return psf / psf.sum()


def _diagonal_psf():
    psf = np.zeros((11, 11))
    for i in range(6):
        psf[5 - i, 5 - i] = 1.0 + i
    return psf / psf.sum()


def _blur(sharp, psf):
    return scipy.ndimage.convolve(sharp, psf, mode="reflect")


def _psnr(a, b):
    return 10 * np.log10(1.0 / np.mean((a - b) ** 2))


@pytest.mark.parametrize("method, options", [("wiener", {"nsr": 1e-3}),
                                             ("wiener", {}),
                                             ("richardson_lucy", {"iterations": 30})])
@pytest.mark.parametrize("psf", [_pan_psf(), _diagonal_psf()], ids=["pan", "diagonal"])
def test_known_blur_round_trip(method, options, psf):
    sharp = _sharp()
    blurry = _blur(sharp, psf)
    out = ev.deblur(blurry, psf, method=method, **options)
    assert _psnr(out, sharp) > _psnr(blurry, sharp) + 5


def test_dtype_shape_and_range_are_preserved():
    sharp = _sharp((60, 80))
    psf = _pan_psf(5, 9)
    grey = _blur(sharp, psf)
    for method in ("wiener", "richardson_lucy"):
        for image in (grey, grey.astype(np.float32), (grey * 255).round().astype(np.uint8),
                      np.dstack([grey, grey ** 2, 1 - grey]).astype(np.float32),
                      (np.dstack([grey] * 3) * 255).astype(np.uint8)):
            out = ev.deblur(image, psf, method=method)
            assert out.shape == image.shape and out.dtype == image.dtype
            if image.dtype.kind == "f":
                assert out.min() >= image.min() and out.max() <= image.max()


def test_colour_is_one_stacked_problem_equal_to_per_channel():
    sharp = np.dstack([_sharp(seed=s) for s in range(3)]).astype(np.float32)
    psf = _diagonal_psf()
    blurry = np.dstack([_blur(sharp[..., c], psf) for c in range(3)])
    blurry = ((blurry - blurry.min((0, 1))) / np.ptp(blurry, (0, 1))).astype(np.float32)  # equal ranges
    for method, options in (("wiener", {"nsr": 1e-3}), ("richardson_lucy", {})):
        colour = ev.deblur(blurry, psf, method=method, **options)
        for c in range(3):
            np.testing.assert_allclose(colour[..., c], ev.deblur(blurry[..., c], psf, method=method,
                                                                 **options), atol=2e-6)


def test_plan_is_reused_and_equals_deblur():
    sharp = _sharp()
    psf = _pan_psf()
    blurry = _blur(sharp, psf).astype(np.float32)
    plan = ev.deconvolution_plan(psf, blurry.shape, method="wiener", nsr=1e-3)
    first = plan(blurry)
    np.testing.assert_array_equal(plan(blurry), first)
    before = plan_module._cached_plan.cache_info()
    a = ev.deblur(blurry, psf * 3, nsr=1e-3)        # equal after normalisation: same plan
    b = ev.deblur(blurry + 0.01, psf, nsr=1e-3)
    after = plan_module._cached_plan.cache_info()
    assert after.hits >= before.hits + 1 and after.maxsize <= 16
    np.testing.assert_array_equal(a, first)
    assert not np.array_equal(a, b)
    assert plan.psf.flags.writeable is False


@pytest.mark.parametrize("image, psf, kwargs, error, match", [
    (np.zeros((8, 8)), np.ones((9, 3)), {}, ValueError, r"psf shape \(9, 3\) is larger than the image"),
    (np.zeros((8, 8)), [[1.0, np.nan]], {}, ValueError, "psf contains NaN"),
    (np.full((8, 8), np.nan), np.ones((3, 3)), {}, ValueError, "image contains NaN"),
    (np.zeros((8, 8)), np.zeros((3, 3)), {}, ValueError, "psf sums to 0.0 and cannot be normalised"),
    (np.zeros((8, 8)), np.zeros((0, 3)), {}, ValueError, "psf is empty"),
    (np.zeros((8, 8)), np.ones((3, 3, 3)), {}, ValueError, "psf must be 2-D"),
    (np.zeros((8, 8)), [[1.0, -0.5]], {}, ValueError, "psf must be non-negative"),
    (np.zeros((8, 8, 3, 1)), np.ones((3, 3)), {}, ValueError, "image shape"),
    (np.zeros((8, 8), bool), np.ones((3, 3)), {}, TypeError, "image dtype bool"),
    (np.zeros((8, 8)), np.ones((3, 3)), {"method": "blind"}, ValueError, "method='blind'"),
    (np.zeros((8, 8)), np.ones((3, 3)), {"nsr": -1.0}, ValueError, "nsr=-1.0"),
    (np.zeros((8, 8)), np.ones((3, 3)), {"iterations": 3}, TypeError, "unknown option"),
    (np.zeros((8, 8)), np.ones((3, 3)), {"method": "richardson_lucy", "iterations": 0}, ValueError,
     "iterations=0"),
    (np.zeros((8, 8)), np.ones((3, 3)), {"pad": -2}, ValueError, "pad=-2"),
    (-np.ones((8, 8)), np.ones((3, 3)), {"method": "richardson_lucy"}, ValueError, "non-negative"),
])
def test_bad_input_is_one_line_naming_the_argument(image, psf, kwargs, error, match):
    with pytest.raises(error, match=match) as info:
        ev.deblur(image, psf, **kwargs)
    assert "\n" not in str(info.value)


def test_plan_rejects_mismatched_channels_and_shapes():
    plan = ev.deconvolution_plan(np.ones((3, 3)), (16, 16, 3))
    with pytest.raises(ValueError, match="image has 4 channels, the plan was built for 3"):
        plan(np.zeros((16, 16, 4)))
    with pytest.raises(ValueError, match="image has no channels, the plan was built for 3"):
        plan(np.zeros((16, 16)))
    with pytest.raises(ValueError, match="differs from the plan's frame_shape"):
        plan(np.zeros((16, 17, 3)))


def test_wiener_equals_scikit_image_on_the_same_padded_problem():
    restoration = pytest.importorskip("skimage.restoration")
    sharp = _sharp((90, 120)).astype(np.float32)
    psf = _diagonal_psf()
    blurry = _blur(sharp, psf).astype(np.float32)
    for regularization in ("identity", "laplacian"):
        plan = ev.deconvolution_plan(psf, blurry.shape, nsr=0.01, regularization=regularization,
                                     boundary="mirror")
        padded = plan.grid.pad_frame(blurry[np.newaxis])[0]
        # ours leaves the zero frequency unregularised (DC gain 1): the same regulariser given to
        # scikit-image as a transfer function (complex, so it is not taken as an impulse response)
        reg = None
        if regularization == "identity":
            reg = np.ones((padded.shape[0], padded.shape[1] // 2 + 1), np.complex64)
            reg[0, 0] = 0
        ours = plan(blurry)
        theirs = plan.grid.crop(restoration.wiener(padded, psf, balance=0.01, reg=reg,
                                                   clip=False)[np.newaxis])[0]
        inside = (ours > blurry.min()) & (ours < blurry.max())     # ours is clipped to the input range
        np.testing.assert_allclose(ours[inside], theirs[inside], atol=1e-5)   # float32 round-off


def test_richardson_lucy_agrees_with_scikit_image_away_from_the_borders():
    restoration = pytest.importorskip("skimage.restoration")
    sharp = _sharp((120, 160)).astype(np.float32) + 0.1
    psf = _pan_psf()
    blurry = _blur(sharp, psf).astype(np.float32)
    pad = 40
    ours = ev.deblur(blurry, psf, method="richardson_lucy", iterations=10, start="flat",
                     boundary="mirror", pad=pad)
    theirs = restoration.richardson_lucy(np.pad(blurry, pad, mode="symmetric"), psf, num_iter=10,
                                         clip=False)[pad:-pad, pad:-pad]
    # scikit-image convolves with zero boundaries, ours periodically on the mirror-padded grid:
    # the two agree once the boundary's influence (k per iteration, decaying) has died out
    inner = (slice(10, -10), slice(24, -24))
    ours, theirs = ours[inner], theirs[inner]
    inside = (ours > blurry.min()) & (ours < blurry.max())     # ours is clipped to the input range
    assert inside.mean() > 0.95
    np.testing.assert_allclose(ours[inside], theirs[inside], atol=1e-4)


def test_sparse_prior_beats_wiener_on_a_piecewise_constant_scene():
    rng = np.random.default_rng(3)
    sharp = np.kron(rng.random((12, 16)), np.ones((8, 8)))          # flat patches, sharp edges
    psf = _pan_psf(9, 17)
    # a little sensor noise (0.5 % of full scale): noise-free, an exact kernel makes the
    # automatic Wiener a near-inverse filter (38 dB), which no prior can beat
    blurry = _blur(sharp, psf) + np.random.default_rng(1).normal(0.0, 0.005, sharp.shape)
    sparse = ev.deblur(blurry, psf, method="sparse")
    wiener = ev.deblur(blurry, psf, method="wiener")
    rl = ev.deblur(blurry, psf, method="richardson_lucy")
    assert _psnr(sparse, sharp) > max(_psnr(wiener, sharp), _psnr(rl, sharp)) + 1
    assert _psnr(sparse, sharp) > _psnr(blurry, sharp) + 6


@pytest.mark.parametrize("options, match", [({"alpha": 1.0}, "alpha=1.0"), ({"weight": 0.0}, "weight=0.0"),
                                            ({"inner": 0}, "inner=0"), ({"nsr": 0.1}, "unknown option")])
def test_sparse_rejects_bad_options(options, match):
    with pytest.raises((ValueError, TypeError), match=match):
        ev.deblur(np.zeros((16, 16)), np.ones((3, 3)), method="sparse", **options)


def test_shrink_matches_a_brute_force_minimiser():
    from eye_vision.deblur.sparse import shrink

    v = np.linspace(-1.5, 1.5, 61)
    grid = np.linspace(-2, 2, 200001)
    for beta in (2.0, 20.0, 200.0):
        for alpha in (0.5, 2 / 3, 0.8):
            w = shrink(v, beta, alpha, steps=6)
            cost = np.abs(grid)[None] ** alpha + beta / 2 * (grid[None] - v[:, None]) ** 2
            best = grid[np.argmin(cost, axis=1)]
            chosen = np.abs(w) ** alpha + beta / 2 * (w - v) ** 2
            optimum = np.abs(best) ** alpha + beta / 2 * (best - v) ** 2
            assert np.all(chosen <= optimum + 1e-6)


# ---- the issue's "done when" on frames rendered with the true rotation homography ----------

def _rendered(motion, scene_name="camera", noisy=False):
    """VGA frame of skimage's `camera` (grey) or `astronaut` (colour), resized to 720 x 880, during
    a 30 fps exposure opening as an MSDSVS saccade / a step 0 -> 4 starts; thesis camera f = 694 px;
    optionally with the default sensor noise (shot + read noise, 8 bits, seeded)."""
    skimage_data = pytest.importorskip("skimage.data")
    import cv2

    import qcontrol as qc

    plant, camera, window = qc.Plant.thesis(), ev.Camera(640, 480, 694.0), (0.0, 1 / 30)
    timeline = qc.saccade(plant, 0, 4) if motion == "saccade" else qc.Timeline.step(0, 4)
    picture = getattr(skimage_data, scene_name)()
    scene = cv2.resize(picture, (880, 720), interpolation=cv2.INTER_CUBIC)
    blurry = ev.render_blurred(scene, camera, plant, timeline, window, samples=512,
                               noise=ev.SensorNoise() if noisy else None, seed=11)
    start = float(qc.simulate(plant, timeline, window[0]))
    sharp = ev.render_view(scene, camera, start)
    _, pan, _ = ev.sub_exposure_angles(plant, timeline, window, samples=512)
    exact = renderer_kernel(pan, start, camera.focal_length_px)          # the renderer's own kernel
    return sharp, blurry, ev.psf_from_timeline(plant, timeline, window, camera), exact


def _psnr8(a, b, mask=None):
    error = (a.astype(float) - b.astype(float)) ** 2
    return 10 * np.log10(255.0 ** 2 / (error[mask] if mask is not None else error).mean())


@pytest.mark.slow
@pytest.mark.parametrize("noisy", [False, True], ids=["clean", "noisy"])
@pytest.mark.parametrize("scene_name", ["camera", "astronaut"])
@pytest.mark.parametrize("motion", ["saccade", "step"])
def test_rendered_frames_meet_the_issue_targets(motion, scene_name, noisy):
    sharp, blurry, psf, exact = _rendered(motion, scene_name, noisy)
    band = np.zeros(sharp.shape[:2], bool)
    band[:48] = band[-48:] = True
    band[:, :64] = band[:, -64:] = True                                    # outer 10 %
    if sharp.ndim == 3:
        band = np.repeat(band[..., None], sharp.shape[2], axis=2)
    base = _psnr8(blurry, sharp)
    gains = {}
    for method in ("wiener", "richardson_lucy", "sparse"):
        out = ev.deblur(blurry, psf, method=method)
        gains[method] = _psnr8(out, sharp) - base
        assert gains[method] >= 3.0, (method, gains[method])
        with_exact = _psnr8(ev.deblur(blurry, exact, method=method), sharp) - base
        assert abs(gains[method] - with_exact) <= 0.5, (method, gains[method], with_exact)
        if method == "richardson_lucy":   # the masked boundary: the border band keeps up
            band_gain = _psnr8(out, sharp, band) - _psnr8(blurry, sharp, band)
            inner_gain = _psnr8(out, sharp, ~band) - _psnr8(blurry, sharp, ~band)
            # noisy: 1.05 dB on camera/saccade, the same at every pad (60-120 px), so it is the band's
            # content (flat sky: amplified noise is most of its error), not the boundary; docs/vision.md
            assert inner_gain - band_gain <= (1.1 if noisy else 1.0), (band_gain, inner_gain)
    if scene_name == "camera":   # astronaut: +0.3 / +0.7 dB on the image plane (docs/vision.md); the
        # cylinder (camera=) meets it there, test_rectified_deblurring_of_a_wide_field_colour_frame
        assert gains["sparse"] >= max(gains["wiener"], gains["richardson_lucy"]) + 1.0, gains


@pytest.mark.parametrize("rows, cols, pad, axes", [(20, 30, (3, 7), (-2, -1)), (20, 30, (0, 7), (-1,)),
                                                   (20, 30, (5, 0), (-2,)), (8, 9, (20, 20), (-2, -1))])
def test_mirror_padding_matches_numpy_symmetric_pad(rows, cols, pad, axes):
    from eye_vision.deblur.grid import Grid

    grid = Grid(rows, cols, pad=pad, axes=axes, workers=1)
    frame = (np.random.default_rng(0).random((2, rows, cols)) * 255).astype(np.uint8)
    (r0, c0), (total_rows, total_cols) = grid.offset, grid.shape
    expected = np.pad(frame.astype(np.float32), ((0, 0), (r0, total_rows - rows - r0),
                                                 (c0, total_cols - cols - c0)), mode="symmetric")
    np.testing.assert_array_equal(grid.pad_frame(frame), expected)
    np.testing.assert_array_equal(grid.crop(expected), frame)


def test_one_dimensional_kernels_transform_one_axis_only():
    plan = ev.deconvolution_plan(_pan_psf(), (64, 80))
    assert plan.grid.axes == (-1,) and plan.grid.pad[0] == 0 and plan.grid.shape[0] == 64
    tilt = ev.deconvolution_plan(_pan_psf().T, (64, 80), method="richardson_lucy")
    assert tilt.grid.axes == (-2,) and tilt.grid.pad[1] == 0
    assert ev.deconvolution_plan(_pan_psf(), (64, 80), method="sparse").grid.axes == (-2, -1)
    sharp = _sharp((64, 80))
    # the tilt result is the pan result transposed (same maths on the other axis)
    pan_out = ev.deblur(_blur(sharp, _pan_psf()), _pan_psf(), nsr=0.01)
    tilt_out = ev.deblur(_blur(sharp.T, _pan_psf().T), _pan_psf().T, nsr=0.01)
    np.testing.assert_allclose(tilt_out, pan_out.T, atol=1e-5)


def test_wiener_taper_boundary_option():
    sharp = _sharp()
    psf = _pan_psf()
    blurry = _blur(sharp, psf)
    for boundary in ("mirror", "taper"):
        out = ev.deblur(blurry, psf, nsr=0.01, boundary=boundary, pad=8)
        assert _psnr(out, sharp) > _psnr(blurry, sharp) + 3
    with pytest.raises(ValueError, match="boundary='zero'"):
        ev.deblur(blurry, psf, boundary="zero")


# ---- cylindrical rectification -----------------------------------------------------------

def test_on_the_cylinder_a_pan_is_the_same_shift_for_every_pixel():
    from eye_vision.deblur.rectify import Rectifier

    camera = ev.Camera(160, 120, 120.0)                 # wide: 67° across, the plane model's worst case
    rng = np.random.default_rng(5)
    scene = scipy.ndimage.gaussian_filter(rng.random((300, 600)), 3.0).astype(np.float32)
    rectifier = Rectifier.build(camera, "pan")
    before = rectifier.to_cylinder(ev.render_view(scene, camera, 0.0))
    after = rectifier.to_cylinder(ev.render_view(scene, camera, 3.0))
    shift = camera.focal_length_px * np.radians(3.0)   # f Δθ on the cylinder, every column
    expected = scipy.ndimage.shift(before, (0.0, -shift), order=3, mode="nearest")
    inner = (slice(10, -10), slice(12, -12))
    assert np.abs(after - expected)[inner].mean() < 0.03 * np.abs(after - before)[inner].mean()
    # on the plane the same rotation moves the edges 1/cos²φ farther than the centre
    centre_shift = camera.focal_length_px * np.tan(np.radians(3.0))     # eq 20
    plane = scipy.ndimage.shift(ev.render_view(scene, camera, 0.0), (0.0, -centre_shift), order=3)
    assert np.abs(ev.render_view(scene, camera, 3.0) - plane)[inner].mean() > \
        5 * np.abs(after - expected)[inner].mean()


@pytest.mark.parametrize("axis", ["pan", "tilt"])
def test_rectifier_round_trip(axis):
    from eye_vision.deblur.rectify import Rectifier

    camera = ev.Camera(96, 64, 80.0)
    frame = _sharp((64, 96)).astype(np.float32)
    rectifier = Rectifier.build(camera, axis)
    back = rectifier.from_cylinder(rectifier.to_cylinder(frame))
    error = np.abs(back - frame)[3:-3, 3:-3]       # two bicubic resamplings
    assert error.mean() < 2e-3 and error.max() < 1e-2   # (the frame spans about 0.3 .. 0.7)
    assert rectifier.to_maps[0].flags.writeable is False


def test_rectified_deblur_checks_the_camera():
    psf = _pan_psf()
    with pytest.raises(ValueError, match="camera is 48x64"):
        ev.deblur(np.zeros((60, 80)), psf, camera=ev.Camera(64, 48, 100.0))
    with pytest.raises(TypeError, match="camera=str"):
        ev.deblur(np.zeros((60, 80)), psf, camera="vga")
    with pytest.raises(ValueError, match="axis='roll'"):
        ev.deblur(np.zeros((60, 80)), psf, camera=ev.Camera(80, 60, 100.0), axis="roll")
    out = ev.deblur((np.random.default_rng(0).random((60, 80, 3)) * 255).astype(np.uint8), psf,
                    camera=ev.Camera(80, 60, 100.0), method="richardson_lucy")
    assert out.shape == (60, 80, 3) and out.dtype == np.uint8


@pytest.mark.slow
def test_rectified_deblurring_of_a_wide_field_colour_frame():
    skimage_data = pytest.importorskip("skimage.data")
    import cv2

    import qcontrol as qc

    plant, camera, window = qc.Plant.thesis(), ev.Camera(640, 480, 694.0), (0.0, 1 / 30)
    timeline = qc.Timeline.step(0, 4)
    scene = cv2.resize(skimage_data.astronaut(), (880, 720), interpolation=cv2.INTER_CUBIC)
    blurry = ev.render_blurred(scene, camera, plant, timeline, window, samples=512)
    sharp = ev.render_view(scene, camera, 0.0)
    psf = ev.psf_from_timeline(plant, timeline, window, camera)
    base = _psnr8(blurry, sharp)
    plain = {m: _psnr8(ev.deblur(blurry, psf, method=m), sharp) - base for m in ("wiener", "sparse")}
    rectified = {m: _psnr8(ev.deblur(blurry, psf, method=m, camera=camera), sharp) - base
                 for m in ("wiener", "richardson_lucy", "sparse")}
    assert rectified["wiener"] > plain["wiener"] + 1.0
    assert rectified["sparse"] > plain["sparse"] + 3.0
    assert rectified["sparse"] >= max(rectified["wiener"], rectified["richardson_lucy"]) + 1.0


def test_plans_for_one_camera_share_its_cylinder_maps():
    """A panorama builds one plan per frame (one PSF each): the camera's cylinder maps are
    built once, not per plan (they cost more than the plan)."""
    camera = ev.Camera(64, 48, 70.0)
    a = np.zeros((5, 5))
    a[2, :3] = 1 / 3
    b = np.zeros((5, 5))
    b[2, 1:] = 1 / 4
    first = ev.deconvolution_plan(a, (48, 64), camera=camera)
    second = ev.deconvolution_plan(b, (48, 64), camera=camera)
    assert first.rectifier is second.rectifier
    assert ev.deconvolution_plan(a, (48, 64), camera=camera, axis="tilt").rectifier is not first.rectifier


def test_richardson_lucy_is_homogeneous_at_16_bit_scale():
    """RL on a frame in 0..65535 equals RL on the same frame in 0..1, times 65535 (review11: the
    float32 iteration on raw 16-bit values overflowed to NaN / inf near dark pixels)."""
    from skimage import data

    import eye_vision as ev
    import qcontrol as qc
    plant, cam = qc.Plant.thesis(), ev.Camera.from_field_of_view(320, 240, horizontal_fov_deg=40.0)
    tl, window = qc.Timeline.step(0, 4), (0.01, 0.04)
    kernel = ev.psf_from_timeline(plant, tl, window, cam)
    frame = ev.render_blurred(data.astronaut() / 255.0, cam, plant, tl, window)
    unit = ev.deblur(frame, kernel, method="richardson_lucy")
    big = ev.deblur(frame * 65535.0, kernel, method="richardson_lucy") / 65535.0
    assert np.isfinite(big).all()
    np.testing.assert_allclose(big, unit, atol=1e-3)   # float32 round-off, 1/4 of an 8-bit level


@pytest.mark.parametrize("shape", [(1, 1), (1, 7), (7, 1), (1, 1, 3)])
def test_one_pixel_wide_frame_deblurs_with_automatic_nsr(shape):
    """review11: the automatic NSR divided by zero on a frame one pixel wide (ZeroDivisionError)."""
    import eye_vision as ev
    frame = np.full(shape, 100, np.uint8)
    out = ev.deblur(frame, np.ones((1, 1)), method="wiener", nsr="auto")
    assert out.shape == frame.shape and np.array_equal(out, frame)
