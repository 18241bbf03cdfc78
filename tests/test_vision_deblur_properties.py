"""Deconvolution properties: DC gain 1 (Wiener), scale equivariance (every method), option errors."""

import numpy as np
import pytest
import scipy.ndimage

import eye_vision as ev


def _pan_psf(length=8, size=15):
    psf = np.zeros((size, size))
    q = size // 2
    psf[q, q - length + 1:q + 1] = np.linspace(1.0, 2.0, length)
    return psf / psf.sum()


def _frame(shape=(64, 80), seed=0):
    rng = np.random.default_rng(seed)
    sharp = scipy.ndimage.gaussian_filter(rng.random(shape), 1.5)
    return scipy.ndimage.convolve(sharp, _pan_psf(), mode="reflect")


@pytest.mark.parametrize("regularization", ["identity", "laplacian"])
@pytest.mark.parametrize("nsr", [1e-4, 0.02, 0.5, 1.0, 10.0, "auto"])
def test_wiener_keeps_a_flat_frame_at_its_level(nsr, regularization):
    # integer frames (clipped to the type's range, not to the frame's): the review's bug gave
    # 40000 / (1 + NSR), e.g. half the level for the automatic NSR of a flat frame (1.0)
    flat = np.full((40, 60), 40000, np.uint16)
    out = ev.deblur(flat, _pan_psf(), method="wiener", nsr=nsr, regularization=regularization)
    np.testing.assert_array_equal(out, flat)


@pytest.mark.parametrize("regularization", ["identity", "laplacian"])
@pytest.mark.parametrize("nsr", [1e-3, 0.02, 0.3, 3.0])
def test_wiener_preserves_the_mean_of_a_frame(nsr, regularization):
    """DC gain exactly 1: the mean of the padded problem is kept, so a frame's mean is kept
    up to its (small) change in the crop; no clipping in the way (the frame sits mid-range)."""
    from eye_vision.deblur.grid import Grid
    from eye_vision.deblur.wiener import WienerSolver

    frame = _frame()[np.newaxis].astype(np.float32)
    grid = Grid(64, 80, pad=(0, 0), axes=(-1,), workers=1)          # no pad: the crop is the grid
    solver = WienerSolver.build(grid, _pan_psf(), nsr=nsr, regularization=regularization)
    out = solver(grid.pad_frame(frame))
    assert float(out.mean()) == pytest.approx(float(frame.mean()), abs=2e-6)
    assert abs(complex(solver.gain.reshape(-1)[0]) - 1.0) < 1e-6


@pytest.mark.parametrize("method, options", [("wiener", {}), ("wiener", {"nsr": 0.01}),
                                             ("richardson_lucy", {}), ("sparse", {})])
@pytest.mark.parametrize("k", [0.25, 4.0, 4095.0])
def test_deblur_is_scale_equivariant(method, options, k):
    """deblur(k·x) = k·deblur(x): a float frame in 0..4095 (12-bit) deblurs like the same in 0..1."""
    x = _frame().astype(np.float32)
    base = ev.deblur(x, _pan_psf(), method=method, **options)
    scaled = ev.deblur(x * np.float32(k), _pan_psf(), method=method, **options)
    np.testing.assert_allclose(scaled, k * base, rtol=2e-4, atol=2e-5 * k)


def test_sparse_on_a_12_bit_float_frame_is_as_good_as_on_0_1():
    """The review's case: floats outside [0, 1] lost 6 dB with the sparse method."""
    rng = np.random.default_rng(3)
    sharp = np.kron(rng.random((8, 10)), np.ones((8, 8)))
    blurry = scipy.ndimage.convolve(sharp, _pan_psf(), mode="reflect")
    unit = ev.deblur(blurry, _pan_psf(), method="sparse")
    twelve = ev.deblur(blurry * 4095, _pan_psf(), method="sparse") / 4095

    def psnr(a):
        return 10 * np.log10(1 / np.mean((a - sharp) ** 2))
    assert psnr(twelve) == pytest.approx(psnr(unit), abs=0.01)


@pytest.mark.parametrize("workers, match", [("x", "workers='x' must be a positive integer"),
                                            (0, "workers=0 must be"), (-3, "workers=-3 must be"),
                                            (1.5, "workers=1.5 must be"), (True, "workers=True must be")])
def test_workers_must_be_a_positive_integer(workers, match):
    with pytest.raises(ValueError, match=match) as info:
        ev.deblur(np.zeros((16, 16)), np.ones((3, 3)), workers=workers)
    assert "\n" not in str(info.value)


def test_deblur_checks_the_frame_once(monkeypatch):
    from eye_vision.deblur import checks, plan

    calls = []
    original = checks.check_frame

    def counting(image, psf_shape):
        calls.append(1)
        return original(image, psf_shape)
    monkeypatch.setattr(plan, "check_frame", counting)
    ev.deblur(np.zeros((16, 16)), np.ones((3, 3)), nsr=0.1)
    assert len(calls) == 1
    ev.deconvolution_plan(np.ones((3, 3)), (16, 16), nsr=0.1)(np.zeros((16, 16)))   # a plan checks too
    assert len(calls) == 2


def _smooth_scene(shape=(240, 320), seed=4, width=4.0):
    rng = np.random.default_rng(seed)
    scene = scipy.ndimage.gaussian_filter(rng.random(shape), width)
    return 0.2 + 0.6 * (scene - scene.min()) / np.ptp(scene)


@pytest.mark.parametrize("sigma", [0.004, 0.01, 0.03, 0.1])
@pytest.mark.parametrize("quantised", [False, True])
def test_noise_estimate_recovers_known_noise_and_matches_scikit_image(sigma, quantised):
    from eye_vision.deblur.wiener import estimate_noise

    pytest.importorskip("pywt")   # scikit-image's estimate_sigma needs PyWavelets
    from skimage.restoration import estimate_sigma

    rng = np.random.default_rng(7)
    clean = _smooth_scene()
    noisy = clean + rng.normal(0.0, sigma, clean.shape)
    if quantised:     # an 8-bit frame: a level is 1/255 ≈ 0.004, so the smallest sigma is ~1 level
        noisy = np.round(np.clip(noisy, 0, 1) * 255) / 255
        sigma = float(np.std(noisy - clean))       # the noise the frame really carries
    ours = estimate_noise(noisy[np.newaxis])
    peer = float(estimate_sigma(noisy))
    # (quantised: the coefficients are multiples of half a level, so within ~half a level)
    assert abs(ours - sigma) <= max(0.12 * sigma, 0.002 if quantised else 0.0)
    if not quantised:   # scikit-image's default db2 wavelet has no half-level steps; Haar has
        assert ours == pytest.approx(peer, rel=0.1)
    else:
        assert abs(ours - peer) <= max(0.12 * sigma, 0.002)


def test_automatic_nsr_follows_the_noise():
    """No floor: the old estimate sat on 0.02 for every noise level below ~0.04."""
    from eye_vision.deblur.wiener import estimate_nsr

    rng = np.random.default_rng(8)
    clean = _smooth_scene(width=1.5)[np.newaxis]
    levels = [estimate_nsr(clean + rng.normal(0, s, clean.shape)) for s in (0.002, 0.01, 0.03)]
    assert levels[0] < levels[1] < levels[2]
    assert levels[2] / levels[1] > 4     # σ² / var(∂x): 9× the noise variance (less its share of ∂x)
    assert estimate_nsr(np.full((1, 32, 32), 0.3)) == 1e6


def test_automatic_wiener_leaves_a_still_frame_alone():
    """A near-delta kernel (the still MSDSVS frame): the automatic filter must not shrink the
    image (the review: 39.27 -> 36.21 dB with the DC bug; a constant NSR from the noise alone
    would shrink every frequency alike)."""
    rng = np.random.default_rng(9)
    sharp = _smooth_scene(width=1.5)
    psf = np.zeros((3, 3))
    psf[1, 1], psf[1, 0] = 0.97, 0.03
    blurry = scipy.ndimage.convolve(sharp, psf, mode="reflect") + rng.normal(0, 0.004, sharp.shape)
    out = ev.deblur(blurry, psf)

    def psnr(a):
        return 10 * np.log10(1 / np.mean((a - sharp) ** 2))
    assert psnr(out) >= psnr(blurry) - 0.5
    assert np.std(out) / np.std(sharp) > 0.97                 # contrast kept, not shrunk
