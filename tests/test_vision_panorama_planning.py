"""Scan planning (§5.1) and the panorama experiments (quick versions are slow-marked)."""

from __future__ import annotations

import numpy as np
import pytest

import eye_vision as ev
import qcontrol as qc
from eye_vision.panorama.planning import plan_scan

CAM = ev.Camera.from_field_of_view(640, 480, horizontal_fov_deg=50.0)
PLANT = qc.Plant.thesis()


def _blur_px(plant, timeline, window) -> float:
    """Independent blur: peak-to-peak content shift from densely simulated angles (eq 20)."""
    t = np.linspace(window.start, window.end, 4001)
    cols = CAM.content_shift_px(pan_deg=qc.simulate(plant, timeline, t))[1]
    return float(np.ptp(cols))


def test_plan_frames_sit_on_the_clock_and_meet_the_bound():
    period = 1 / 30
    plan = plan_scan(PLANT, [0, 4, 8, 12, 16], CAM, frame_period_s=period, exposure_s=0.01, max_blur_px=1.0)
    assert plan.success
    tl = plan.timeline
    starts = np.array([e.start for e in tl.exposures])
    np.testing.assert_allclose(starts / period, np.rint(starts / period), atol=1e-9)
    np.testing.assert_array_equal(np.rint(starts / period).astype(int), plan.frame_ticks)
    assert tl.levels_at(tl.end_time + 1.0) == 16
    for window in tl.exposures:
        assert _blur_px(tl.plant, tl, window) <= 1.0 + 1e-3


def test_plan_is_the_earliest_frame_a_brute_force_finds():
    # one move per method: the planner's tick equals an exhaustive scan of ticks
    period, exposure = 1 / 30, 0.01
    for method in ("msdsvs", "time_optimal", "step"):
        plan = plan_scan(PLANT, [0, 6], CAM, frame_period_s=period, exposure_s=exposure, max_blur_px=0.5,
                         methods=[method])
        tl = plan.timeline
        first_ok = next(k for k in range(1, 200)
                        if k * period + exposure >= tl.end_time - 1e-12
                        and _blur_px(tl.plant, tl, qc.Exposure(k * period, k * period + exposure)) <= 0.5)
        assert plan.frame_ticks[1] == first_ok, method


def test_vibration_suppression_scans_faster_than_steps_and_accept_is_applied():
    both = plan_scan(PLANT, [0, 4, 8], CAM, max_blur_px=1.0)
    steps = plan_scan(PLANT, [0, 4, 8], CAM, max_blur_px=1.0, methods=["step"])
    assert both.total_time_s < steps.total_time_s and "step" not in both.move_methods
    seen = []

    def not_before_50_ms(timeline, window):      # e.g. a quality test that fails early frames
        seen.append(window.start)
        return window.start == 0.0 or window.start > 0.05

    quick = plan_scan(PLANT, [0, 4], CAM, max_blur_px=1.0, methods=["time_optimal"])
    picky = plan_scan(PLANT, [0, 4], CAM, max_blur_px=1.0, methods=["time_optimal"], accept=not_before_50_ms)
    assert quick.timeline.exposures[1].start < 0.05 < picky.timeline.exposures[1].start
    assert len(seen) > 2


def test_plan_failure_and_bad_inputs():
    fail = plan_scan(PLANT, [0, 8], CAM, max_blur_px=0.01, methods=["step"], max_wait_frames=2)
    assert not fail.success and fail.timeline is None and "move 0 (0->8)" in fail.message
    assert np.isnan(fail.total_time_s)
    with pytest.raises(ValueError, match="exposure_s=0.05 must be in"):
        plan_scan(PLANT, [0, 4], CAM, exposure_s=0.05)
    with pytest.raises(ValueError, match="methods="):
        plan_scan(PLANT, [0, 4], CAM, methods=["bang"])
    with pytest.raises(ValueError, match="max_blur_px=-1"):
        plan_scan(PLANT, [0, 4], CAM, max_blur_px=-1)


@pytest.mark.slow
def test_panorama_sweep_quick_runs_and_deblurring_wins():
    from eye_vision.experiments.panorama_sweep import panorama_sweep

    result = panorama_sweep(quick=True, frame_size=(640, 480))   # VGA: the blur the thesis had
    diff = dict(zip(result.column("case"), result.column("difference"), strict=True))
    ours = diff["dynamics + Wiener deblurring"]
    # against the strongest baselines: the blurry frames where they are best placed (the PSF
    # centroid), and the feature-based stitcher given the same deblurred frames (or blurry)
    peers = {k: v for k, v in diff.items() if k.startswith("cv2.Stitcher")}
    assert len(peers) == 2 and any("deblurred frames" in k for k in peers)
    # Fig 60's comparison: the same blurry frames, placed by the model (at the PSF centroid)
    # or by features.  The stitcher given OUR deblurred frames is reported beside it, not
    # asserted: on a dense, textured sweep it can match or beat the model's placement
    blurry_peer = next(v for k, v in peers.items() if "deblurred frames" not in k)
    strongest = min([diff["dynamics, blurry at the PSF centroid (eqs 30-32)"]]
                    + ([] if np.isnan(blurry_peer) else [blurry_peer]))
    assert ours < 0.85 * strongest
    assert any(n.startswith("strongest baseline:") for n in result.notes)
    shift = dict(zip(result.column("case"), result.column("misalignment mean px"), strict=True))
    assert shift["dynamics + Wiener deblurring"] < 0.5
    assert "comparison" in result.images and result.images["comparison"].ndim == 3


@pytest.mark.slow
def test_scan_tradeoff_quick_runs():
    from eye_vision.experiments.panorama_scan import scan_tradeoff

    result = scan_tradeoff(quick=True)
    rows = [r for r in result.rows if not np.isnan(r[2])]
    assert {r[0] for r in rows} >= {"step"} and result.images["fig53"].ndim == 3


def test_scan_experiment_docstring_states_the_planner_clock_it_uses():
    import re

    from eye_vision.experiments import panorama_scan

    said = {float(f) for f in re.findall(r"(\d+(?:\.\d+)?) fps", panorama_scan.__doc__)}
    assert said == {1 / panorama_scan.PLANNER_FRAME_PERIOD_S}


# --- the quality bound after deblurring --------------------------------------------------------

def _simulated_wiener_psnr(psf, noise_sigma, image_sigma=0.2, size=128, trials=6, seed=0):
    """Monte-Carlo: natural-spectrum images blurred (circularly) by ``psf``, noise added, the
    ideal Wiener filter applied; PSNR of the mean squared error against the sharp images."""
    rng = np.random.default_rng(seed)
    f = np.fft.fftfreq(size)
    spectrum = 1.0 / (f[:, None] ** 2 + f[None, :] ** 2 + (1.0 / size) ** 2)
    spectrum[0, 0] = 0.0
    spectrum *= image_sigma ** 2 / spectrum.mean()
    otf = np.fft.fft2(psf / psf.sum(), s=(size, size))
    wiener = np.conj(otf) * spectrum / (np.abs(otf) ** 2 * spectrum + noise_sigma ** 2)
    errors = []
    for _ in range(trials):
        sharp = np.fft.ifft2(np.sqrt(spectrum) * np.fft.fft2(rng.standard_normal((size, size)))).real
        blurry = np.fft.ifft2(otf * np.fft.fft2(sharp)).real + rng.normal(0, noise_sigma, (size, size))
        restored = np.fft.ifft2(wiener * np.fft.fft2(blurry)).real
        errors.append(np.mean((restored - sharp) ** 2))
    return -10 * np.log10(np.mean(errors))


@pytest.mark.parametrize("length", [1, 4, 9, 21])
def test_predicted_psnr_matches_a_simulated_wiener_restoration(length):
    from eye_vision.panorama.planning import predicted_psnr_db

    psf = np.zeros((5, 25))
    psf[2, :length] = 1.0
    psf[1:4, length // 2] += 0.5                      # a little tilt wobble
    for noise in (0.003, 0.02):
        assert predicted_psnr_db(psf, noise_sigma=noise) == pytest.approx(
            _simulated_wiener_psnr(psf, noise), abs=0.3)


def test_plan_meets_a_minimum_quality_after_deblurring():
    from eye_vision.panorama.planning import predicted_psnr_db

    levels, exposure = [0, 4, 8, 12], 0.02
    loose = plan_scan(PLANT, levels, CAM, max_blur_px=10.0, methods=["step"], exposure_s=exposure)
    bounded = plan_scan(PLANT, levels, CAM, max_blur_px=10.0, min_psnr_db=34.0, methods=["step"],
                        exposure_s=exposure)
    strict = plan_scan(PLANT, levels, CAM, max_blur_px=10.0, min_psnr_db=37.0, methods=["step"],
                       exposure_s=exposure)
    assert loose.success and bounded.success and strict.success
    tl = bounded.timeline
    psnr = [predicted_psnr_db(ev.psf_from_timeline(tl.plant, tl, w, CAM)) for w in tl.exposures]
    assert min(psnr) >= 34.0 and psnr == pytest.approx(bounded.psnr_db)
    lax = loose.timeline
    assert min(predicted_psnr_db(ev.psf_from_timeline(lax.plant, lax, w, CAM)) for w in lax.exposures) < 34.0
    assert loose.total_time_s < bounded.total_time_s < strict.total_time_s
    assert "predicted PSNR >= 3" in bounded.message and loose.psnr_db == ()
    beyond = plan_scan(PLANT, levels, CAM, max_blur_px=10.0, min_psnr_db=45.0, exposure_s=exposure)
    assert not beyond.success and "nothing can be planned" in beyond.message     # noise-limited: 40 dB
    with pytest.raises(ValueError, match="min_psnr_db='high'"):
        plan_scan(PLANT, levels, CAM, min_psnr_db="high")


@pytest.mark.slow
def test_blending_study_quick_multiband_needs_feathered_weights_and_cubic_is_closer():
    from eye_vision.experiments.panorama_blending import blending_study

    result = blending_study(quick=True)
    score = {(r[0], r[1], r[3]): (r[4], r[6]) for r in result.rows}
    for warp in ("linear", "cubic"):
        # binary masks step at every frame border in the finest band: worse than feathered weights
        assert score[("multiband", "feather", warp)][0] < score[("multiband", "mask", warp)][0]
    # the cubic warp brings the panorama of sharp frames closer to the scene itself
    assert score[("feather", "feather", "cubic")][1] < 0.8 * score[("feather", "feather", "linear")][1]
