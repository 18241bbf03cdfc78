"""eye_vision.panorama: placements against ground truth, projections, blending modes,
incremental = batch, zero overlap, 2-DOF angles, refinement (tests of the stitching core)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.ndimage as ndi
from skimage.registration import phase_cross_correlation

import eye_vision as ev
import qcontrol as qc
from eye_vision.panorama import Canvas, Compositor, Placement, choose_projection, placements_from_model
from eye_vision.panorama.alignment import measured_misalignment_px, placement_error_px
from eye_vision.panorama.refinement import model_band_deg, refine_placements
from eye_vision.panorama.registration import band_limited_shift
from eye_vision.panorama.stitching import deblur_frames

CAM = ev.Camera(160, 120, 150.0)


@pytest.fixture(scope="module")
def scene() -> np.ndarray:
    rng = np.random.default_rng(7)
    texture = ndi.gaussian_filter(rng.random((420, 700)), 1.2)
    texture = (texture - texture.min()) / np.ptp(texture)
    return (255 * texture).astype(np.uint8)


def _reference_view(scene: np.ndarray, pano: ev.Panorama) -> np.ndarray:
    """The scene rendered straight onto a planar canvas (independent of the warpers), with
    the cubic resampling the frames are rendered and warped with."""
    x, y, w, h = pano.canvas.roi
    wide = ev.Camera(w, h, pano.canvas.scale, principal_point=(-x, -y))
    return ev.render_view(scene, wide, *pano.canvas.reference, interpolation="cubic")


# --- placements ------------------------------------------------------------------------------

def test_start_placement_is_the_simulated_angle_at_the_exposure_start():
    plant = qc.Plant.thesis()
    tl = qc.Timeline.step(0, 6)
    windows = [(0.004, 0.037), (0.02, 0.053), (0.2, 0.233)]
    placed = placements_from_model(plant, tl, windows, CAM, anchor="start")
    expected = [float(qc.simulate(plant, tl, w[0])) for w in windows]
    assert [p.pan_deg for p in placed] == pytest.approx(expected, abs=1e-12)
    assert all(p.tilt_deg == 0.0 and p.source == "start" for p in placed)


@pytest.mark.parametrize(("axis", "degrees_per_level", "start_level"),
                         [("pan", 0.6407, 0), ("tilt", 0.6407, 0), ("pan", 2.5, 8), ("tilt", 2.5, 8)])
def test_centroid_placement_is_the_time_average_of_the_content_shift(axis, degrees_per_level, start_level):
    # independent of the PSF: eq 20 with the rotation since the start, on densely simulated
    # angles, averaged over the exposure; level 8 at 2.5°/level starts 20° off axis, where
    # eq 31's θ₀ + arctan(−K/f) and a tangent form arctan(tan θ₀ − K/f) differ by degrees
    plant = dataclasses.replace(qc.Plant.thesis(), degrees_per_level=degrees_per_level)
    tl = qc.Timeline.step(start_level, start_level + 6)
    window = (0.004, 0.037)
    cog, = placements_from_model(plant, tl, [window], CAM, anchor="centroid", axis=axis)
    t = np.linspace(*window, 20001)
    theta = np.radians(qc.simulate(plant, tl, t))
    expected = math.degrees(theta[0] + math.atan(np.mean(np.tan(theta - theta[0]))))
    got = cog.pan_deg if axis == "pan" else cog.tilt_deg
    assert got == pytest.approx(expected, abs=2e-3)
    assert (cog.tilt_deg if axis == "pan" else cog.pan_deg) == 0.0


def test_deblurred_frames_line_up_at_the_exposure_start(scene):
    plant = qc.Plant.thesis()
    tl = qc.Timeline.step(0, 4).replace(exposures=[(0.002, 0.027)])
    window = tl.exposures[0]
    start = float(qc.simulate(plant, tl, window.start))
    blurry = ev.render_blurred(scene, CAM, plant, tl, window)
    psf = ev.psf_from_timeline(plant, tl, window, CAM)
    reference = ev.stitch([ev.render_view(scene, CAM, start)], angles=[start], camera=CAM)
    pano = ev.stitch([blurry], plant=plant, timeline=tl, camera=CAM, deblur="wiener",
                     deblur_options={"nsr": 1e-3}, canvas=reference.canvas)
    assert pano.placements[0].pan_deg == start and pano.placements[0].source == "start"
    shift = measured_misalignment_px([ev.deblur(blurry, psf, nsr=1e-3)], pano.placements, CAM,
                                     reference.canvas, reference.image, reference.covered)[0]
    assert abs(ev.psf_centroid(psf)[1]) > 4            # the blur is several pixels long ...
    assert np.hypot(*shift) < 0.3                       # ... yet the deblurred frame sits at the start


def test_blurry_frames_are_best_placed_at_the_psf_centroid():
    # ground truth: the view angle whose sharp frame is closest (least squares) to the blurry one
    rng = np.random.default_rng(11)
    smooth = ndi.gaussian_filter(rng.random((420, 700)), 6.0)
    smooth = ((smooth - smooth.min()) / np.ptp(smooth)).astype(np.float32)
    plant = qc.Plant.thesis()
    tl = qc.Timeline.step(0, 4).replace(exposures=[(0.002, 0.027)])
    blurry = ev.render_blurred(smooth, CAM, plant, tl, tl.exposures[0])
    angles = np.linspace(0.0, 2.6, 105)
    errors = [float(np.mean((blurry - ev.render_view(smooth, CAM, a))[10:-10, 20:-20] ** 2)) for a in angles]
    k = int(np.argmin(errors))
    e0, e1, e2 = errors[k - 1:k + 2]
    best = angles[k] + (angles[1] - angles[0]) * 0.5 * (e0 - e2) / (e0 - 2 * e1 + e2)
    pano = ev.stitch([blurry], plant=plant, timeline=tl, camera=CAM)
    start, = placements_from_model(plant, tl, tl.exposures, CAM, anchor="start")
    centroid = pano.placements[0]
    assert centroid.source == "centroid"
    assert abs(centroid.pan_deg - best) < 0.05 * abs(best - start.pan_deg)
    assert abs(centroid.pan_deg - best) * CAM.pixels_per_degree() < 0.2     # pixels


def test_centroid_placement_of_the_same_motion_does_not_depend_on_the_start_angle():
    # a pure rotation: the blurry frame, hence its placement, moves with θ₀ and nothing else
    plant = dataclasses.replace(qc.Plant.thesis(), degrees_per_level=2.5)
    window = (0.002, 0.027)
    placed = [placements_from_model(plant, qc.Timeline.step(level, level + 2), [window], CAM,
                                    anchor="centroid")[0].pan_deg - 2.5 * level for level in (0, 6, 10)]
    assert placed == pytest.approx([placed[0]] * 3, abs=1e-6)
    assert placed[0] > 3.0                                   # a 5° move, 3° of it in the exposure


def test_blurry_frames_off_axis_are_best_placed_at_the_psf_centroid():
    # the least-squares ground truth of the test above, 15° off axis
    rng = np.random.default_rng(11)
    smooth = ndi.gaussian_filter(rng.random((600, 1400)), 6.0)
    smooth = ((smooth - smooth.min()) / np.ptp(smooth)).astype(np.float32)
    plant = dataclasses.replace(qc.Plant.thesis(), degrees_per_level=2.5)
    tl = qc.Timeline.step(6, 8).replace(exposures=[(0.002, 0.027)])
    blurry = ev.render_blurred(smooth, CAM, plant, tl, tl.exposures[0])
    start, = placements_from_model(plant, tl, tl.exposures, CAM, anchor="start")
    angles = np.linspace(start.pan_deg, start.pan_deg + 5.2, 209)
    errors = [float(np.mean((blurry - ev.render_view(smooth, CAM, a))[10:-10, 20:-20] ** 2)) for a in angles]
    k = int(np.argmin(errors))
    e0, e1, e2 = errors[k - 1:k + 2]
    best = angles[k] + (angles[1] - angles[0]) * 0.5 * (e0 - e2) / (e0 - 2 * e1 + e2)
    centroid, = placements_from_model(plant, tl, tl.exposures, CAM, anchor="centroid")
    assert abs(centroid.pan_deg - best) < 0.05 * abs(best - start.pan_deg)


def test_masking_the_deblurred_border_beats_keeping_it_at_the_seams(scene):
    # a deblurred frame is unreliable within its PSF's reach of the border (content it never
    # saw); "mask" leaves that band to the neighbours, "keep" blends it in
    plant = qc.Plant.thesis()
    tl = qc.Timeline.step(0, 8).replace(exposures=[(0.002, 0.027), (0.03, 0.055), (0.06, 0.085)])
    frames = [ev.render_blurred(scene, CAM, plant, tl, w) for w in tl.exposures]
    starts = placements_from_model(plant, tl, tl.exposures, CAM, anchor="start")
    sharp = ev.stitch([ev.render_view(scene, CAM, p.pan_deg) for p in starts],
                      angles=[p.pan_deg for p in starts], camera=CAM)
    pano = {border: ev.stitch(frames, plant=plant, timeline=tl, camera=CAM, deblur="wiener",
                              deblur_options={"nsr": 1e-3}, deblur_border=border, canvas=sharp.canvas)
            for border in ("mask", "keep")}
    masked, kept = pano["mask"], pano["keep"]
    _, reach = deblur_frames(frames, plant, tl, tl.exposures, CAM)
    widest = max(c for _, c in reach)
    assert widest >= 4                                           # the blur reaches several pixels
    # between the rows all frames span, only the panorama's outer bands go: the neighbours
    # cover the inner ones
    lost = (kept.covered & ~masked.covered)[10:-10]
    cols = np.nonzero(lost.any(axis=0))[0]
    lo, hi = np.nonzero(kept.covered[10:-10].all(axis=0))[0][[0, -1]]
    assert cols.size and np.all((cols <= lo + widest + 1) | (cols >= hi - widest - 1))
    assert (masked.covered & ~kept.covered).sum() < 1e-3 * kept.covered.sum()   # edge rasterisation
    rows_lost = kept.covered.sum(axis=0) - masked.covered.sum(axis=0)
    assert np.abs(rows_lost[lo + widest + 2:hi - widest - 1]).max() <= 2   # a pan blur masks no rows
    seams = masked.covered & sharp.covered & (masked.image != kept.image)
    assert seams.sum() > 0.1 * masked.covered.sum()
    error = {name: float(np.abs(p.image.astype(float) - sharp.image)[seams].mean()) for name, p in pano.items()}
    assert error["mask"] < 0.85 * error["keep"], error


# --- projection ------------------------------------------------------------------------------

def test_projection_follows_the_swept_field_and_can_be_forced():
    narrow = [Placement(0.0), Placement(10.0)]
    wide = [Placement(a) for a in np.arange(0.0, 121.0, 20.0)]
    both = [Placement(a, t) for a in (-50.0, 50.0) for t in (-50.0, 50.0)]
    assert choose_projection(narrow, CAM) == "plane"
    assert choose_projection(wide, CAM) == "cylindrical"
    assert choose_projection(both, CAM) == "spherical"
    assert Canvas.covering(wide, CAM, projection="plane").projection == "plane"
    assert choose_projection(narrow, CAM, planar_limit_deg=50.0) == "cylindrical"


def test_cylindrical_vs_planar_on_a_wide_sweep():
    angles = np.arange(0.0, 81.0, 10.0)
    plan = [Placement(a) for a in angles]
    cyl = Canvas.covering(plan, CAM)
    plane = Canvas.covering(plan, CAM, projection="plane")
    assert cyl.projection == "cylindrical"
    # on the cylinder a pan is a pure shift of f·Δθ; on the plane the step grows off axis
    x_cyl = np.array([cyl.point(p, CAM, *CAM.principal_point)[0] for p in plan])
    x_plane = np.array([plane.point(p, CAM, *CAM.principal_point)[0] for p in plan])
    assert np.diff(x_cyl) == pytest.approx(CAM.focal_length_px * math.radians(10.0), abs=0.02)
    steps = np.diff(x_plane)
    assert steps[-1] > 1.3 * steps[len(steps) // 2 - 1]
    assert plane.shape[1] > 1.3 * cyl.shape[1]


def test_cylindrical_panorama_of_a_wide_sweep_is_consistent_between_neighbours():
    # frames of a wide textured cylinder-free world: views of a cube map are unavailable, so
    # project each frame of a planar scene and check neighbours agree where they overlap
    rng = np.random.default_rng(3)
    scene = ndi.gaussian_filter(rng.random((1200, 3000)), 1.5).astype(np.float32)
    angles = [0.0, 12.0, 24.0, 36.0, 48.0]
    frames = [ev.render_view(scene, CAM, a) for a in angles]
    pano = ev.stitch(frames, angles=angles, camera=CAM, projection="cylindrical")
    shifts = measured_misalignment_px(frames, pano.placements, CAM, pano.canvas, pano.image, pano.covered)
    assert np.abs(shifts).max() < 0.3


# --- compositing -----------------------------------------------------------------------------

def test_panorama_matches_a_direct_rendering_of_the_scene(scene):
    angles = [0.0, 4.0, 8.0, 12.0]
    frames = [ev.render_view(scene, CAM, a, interpolation="cubic") for a in angles]
    for blend, tolerance in (("feather", 1.0), ("multiband", 1.0), ("none", 1.0)):
        pano = ev.stitch(frames, angles=angles, camera=CAM, blend=blend, interpolation="cubic")
        direct = _reference_view(scene, pano)
        diff = np.abs(pano.image.astype(float) - direct)[pano.covered]
        assert diff.mean() < tolerance, blend


def test_two_dof_angles_grid(scene):
    angles = [(p, t) for t in (-5.0, 5.0) for p in (-6.0, 0.0, 6.0)]
    frames = [ev.render_view(scene, CAM, p, t, interpolation="cubic") for p, t in angles]
    pano = ev.stitch(frames, angles=angles, camera=CAM, interpolation="cubic")
    assert pano.canvas.reference == (0.0, 0.0)
    assert pano.canvas.shape[0] > CAM.height + 20 and pano.canvas.shape[1] > CAM.width + 20
    direct = _reference_view(scene, pano)
    assert np.abs(pano.image.astype(float) - direct)[pano.covered].mean() < 1.0
    assert [(p.pan_deg, p.tilt_deg) for p in pano.placements] == angles


@pytest.mark.parametrize("blend", ["feather", "multiband", "none"])
def test_incremental_equals_batch(scene, blend):
    plant = qc.Plant.thesis()
    tl = qc.saccade(plant, 0, 8).replace(exposures=[(0.0, 0.01), (0.012, 0.032), (0.1, 0.12)])
    frames = [ev.render_blurred(scene, CAM, plant, tl, w) for w in tl.exposures]
    batch = ev.stitch(frames, plant=plant, timeline=tl, camera=CAM, blend=blend)
    plan = placements_from_model(plant, tl, tl.exposures, CAM, anchor="centroid")
    comp = Compositor.for_plan(plan, CAM, dtype=np.uint8, channels=1, blend=blend)
    snapshots = []

    def on_frame(frame, placement):          # a frame-grabber callback
        comp.add(frame, placement)
        snapshots.append(comp.panorama()[1].sum())

    for frame, placement in zip(frames, plan, strict=True):
        on_frame(frame, placement)
    image, covered = comp.panorama()
    np.testing.assert_array_equal(image, batch.image)
    np.testing.assert_array_equal(covered, batch.covered)
    assert snapshots[0] < snapshots[1] <= snapshots[2]     # the panorama grows frame by frame


def test_incremental_with_deblurring_equals_batch(scene):
    """Each frame deblurred inside the frame callback (its own plan), previews between
    frames, then the same panorama as ``ev.stitch(deblur="wiener")``."""
    from eye_vision.deblur import deconvolution_plan
    from eye_vision.panorama.stitching import psf_reach

    plant = qc.Plant.thesis()
    tl = qc.saccade(plant, 0, 8).replace(exposures=[(0.0, 0.01), (0.012, 0.032), (0.1, 0.12)])
    frames = [ev.render_blurred(scene, CAM, plant, tl, w) for w in tl.exposures]
    batch = ev.stitch(frames, plant=plant, timeline=tl, camera=CAM, deblur="wiener")
    plan = placements_from_model(plant, tl, tl.exposures, CAM, anchor="start")
    comp = Compositor.for_plan(plan, CAM, dtype=np.uint8, channels=1)
    for frame, window, placement in zip(frames, tl.exposures, plan, strict=True):
        psf = ev.psf_from_timeline(plant, tl, window, CAM)
        reach = psf_reach(psf)
        margin = (min(reach[0], CAM.height // 4), min(reach[1], CAM.width // 4))
        comp.add(frame, placement, margin=margin,
                 deblur=deconvolution_plan(psf, frame.shape, camera=CAM, axis="pan"))
        comp.panorama()                                  # a preview does not disturb what follows
    image, covered = comp.panorama()
    np.testing.assert_array_equal(covered, batch.covered)
    assert np.abs(image.astype(int) - batch.image).max() <= 0
    plain = ev.stitch(frames, plant=plant, timeline=tl, camera=CAM, anchor="start", canvas=batch.canvas)
    assert np.abs(plain.image.astype(int) - batch.image)[covered & plain.covered].max() > 10   # deblur acts


def test_incremental_refinement_against_the_panorama_so_far(scene):
    truth = [0.0, 5.0, 10.0, 15.0]
    frames = [ev.render_view(scene, CAM, a) for a in truth]
    guess = [Placement(0.0), Placement(5.4), Placement(9.7), Placement(15.3)]
    comp = Compositor.for_plan(guess, CAM, dtype=np.uint8, channels=1)
    used = [comp.add(f, g, band_deg=1.0) for f, g in zip(frames, guess, strict=True)]
    error = placement_error_px(used, [Placement(a) for a in truth], CAM, comp.canvas)
    assert placement_error_px(guess, [Placement(a) for a in truth], CAM, comp.canvas).max() > 1.0
    assert error.max() < 0.2 and [s.accepted for s in comp.refinement] == [False, True, True, True]
    assert comp.placements == tuple(used)
    flat = Compositor.for_plan(guess, CAM, dtype=np.uint8, channels=1)
    kept = [flat.add(np.full_like(f, 80), g, band_deg=1.0) for f, g in zip(frames, guess, strict=True)]
    assert kept == guess and {s.reason for s in flat.refinement[1:]} == {"textureless overlap"}


def test_feather_and_multiband_do_not_depend_on_frame_order(scene):
    angles = [0.0, 3.0, 6.0]
    frames = [ev.render_view(scene, CAM, a) for a in angles]
    for blend in ("feather", "multiband"):
        forward = ev.stitch(frames, angles=angles, camera=CAM, blend=blend)
        backward = ev.stitch(frames[::-1], angles=angles[::-1], camera=CAM, blend=blend,
                             canvas=forward.canvas)
        diff = np.abs(forward.image.astype(int) - backward.image.astype(int))
        assert diff.max() <= 1, blend


def test_zero_overlap_frames(scene):
    tele = ev.Camera(160, 120, 300.0)          # 30 deg field, frames 34 deg apart: a gap
    angles = [-17.0, 17.0]
    frames = [ev.render_view(scene, tele, a, interpolation="cubic") for a in angles]
    pano = ev.stitch(frames, angles=angles, camera=tele, interpolation="cubic")
    _, parts = ndi.label(pano.covered)
    assert parts == 2
    direct = _reference_view(scene, pano)
    assert pano.canvas.projection == "plane"
    assert np.abs(pano.image.astype(float) - direct)[pano.covered].mean() < 2.0
    refined = ev.stitch(frames, angles=angles, camera=tele, refine=True, band_deg=1.0)
    assert not refined.refinement[1].accepted and "overlap 0%" in refined.refinement[1].reason
    assert refined.placements == pano.placements


def test_colour_float_frames_keep_their_dtype_and_values():
    frames = [np.full((120, 160, 3), 0.25, np.float32), np.full((120, 160, 3), 0.25, np.float32)]
    pano = ev.stitch(frames, angles=[0.0, 5.0], camera=CAM)
    assert pano.image.dtype == np.float32 and pano.image.shape[2] == 3
    assert np.abs(pano.image[pano.covered] - 0.25).max() < 1e-3
    assert not pano.image.flags.writeable and not pano.covered.flags.writeable


def test_twelve_bit_frames_in_uint16_keep_at_least_the_precision_of_uint8():
    # 17 frames over every pixel; the canvas sits half a pixel off the frame grid, so the
    # bilinear warp is the mean of 2x2 neighbours: an exact reference in float
    rng = np.random.default_rng(3)
    base = ndi.gaussian_filter(rng.random((120, 160)), 2.0)
    base = (base - base.min()) / np.ptp(base)

    def relative_error(frame, peak):
        pano = ev.stitch([frame] * 17, angles=[0.0] * 17, camera=CAM, interpolation="linear")
        f = frame.astype(float)
        reference = (f[:-1, :-1] + f[1:, :-1] + f[:-1, 1:] + f[1:, 1:]) / 4
        assert pano.image.shape == reference.shape and pano.image.dtype == frame.dtype
        levels = len(np.unique(pano.image[pano.covered]))
        return float(np.abs(pano.image - reference)[pano.covered].mean()) / peak, levels

    error8, _ = relative_error(np.rint(255 * base).astype(np.uint8), 255)
    frame12 = np.rint(4095 * base).astype(np.uint16)
    error12, levels12 = relative_error(frame12, 4095)
    assert error12 < error8 < 2e-3            # finer levels: no worse than 8 bits
    assert levels12 > 0.4 * len(np.unique(frame12))     # hundreds of levels kept, not ~100


# --- registration and refinement --------------------------------------------------------------

def test_band_limited_shift_agrees_with_scikit_image():
    rng = np.random.default_rng(5)
    ref = ndi.gaussian_filter(rng.random((128, 160)), 1.5)
    true = (2.35, -5.7)
    mov = ndi.shift(ref, true, order=3, mode="reflect")
    ours = band_limited_shift(ref, mov, max_shift=(10, 10)).shift
    window = np.outer(np.hanning(128), np.hanning(160))       # both libraries see windowed patches
    theirs, _, _ = phase_cross_correlation((ref - ref.mean()) * window, (mov - mov.mean()) * window,
                                           upsample_factor=50)
    assert ours == pytest.approx(true, abs=0.05)
    assert ours == pytest.approx(tuple(-theirs), abs=0.15)    # skimage: shift that registers back


def test_band_limited_shift_ignores_peaks_outside_the_band():
    rng = np.random.default_rng(9)
    ref = ndi.gaussian_filter(rng.random((128, 128)), 1.5)
    mov = np.roll(ref, 20, axis=1)
    assert band_limited_shift(ref, mov, max_shift=(25, 25)).shift[1] == pytest.approx(20, abs=0.05)
    inside = band_limited_shift(ref, mov, max_shift=(5, 5))
    assert abs(inside.shift[1]) <= 5.0 + 1.0 and inside.significance < 12


def test_refinement_corrects_angle_errors_inside_the_band(scene):
    truth = [0.0, 5.0, 10.0, 15.0]
    frames = [ev.render_view(scene, CAM, a) for a in truth]
    guess = [Placement(0.0), Placement(5.4), Placement(9.7), Placement(15.3)]
    canvas = Canvas.covering(guess, CAM)
    fixed, steps = refine_placements(frames, guess, CAM, canvas, band_deg=1.0, axes=("pan",),
                                     value_range=255.0)
    before = placement_error_px(guess, [Placement(a) for a in truth], CAM, canvas)
    after = placement_error_px(fixed, [Placement(a) for a in truth], CAM, canvas)
    assert before.max() > 1.0
    assert after.max() < 0.2                    # chained 1/10-px registrations
    assert all(s.accepted for s in steps[1:]) and all(p.tilt_deg == 0.0 for p in fixed)


def test_refinement_keeps_the_prediction_on_textureless_overlaps_and_outside_the_band(scene):
    flat = [np.full((120, 160), 90, np.uint8)] * 2
    guess = [Placement(0.0), Placement(5.3)]
    _, steps = refine_placements(flat, guess, CAM, Canvas.covering(guess, CAM), band_deg=1.0,
                                 value_range=255.0)
    assert steps[1].reason == "textureless overlap" and not steps[1].accepted
    frames = [ev.render_view(scene, CAM, a) for a in (0.0, 5.0)]
    wrong = [Placement(0.0), Placement(7.0)]                   # 2 deg off, band only 0.5 deg
    fixed, steps = refine_placements(frames, wrong, CAM, Canvas.covering(wrong, CAM), band_deg=0.5,
                                     axes=("pan",), value_range=255.0)
    assert abs(fixed[1].pan_deg - 7.0) <= 0.5 + 1e-9


def test_model_band_grows_with_the_frequency_uncertainty():
    plant, tl = qc.Plant.thesis(), qc.Timeline.step(0, 8)
    windows = [(0.0, 0.01), (0.03, 0.04), (0.06, 0.07)]
    small = model_band_deg(plant, tl, windows, CAM, frequency_uncertainty=0.02)
    large = model_band_deg(plant, tl, windows, CAM, frequency_uncertainty=0.10)
    floor = 2.0 / CAM.pixels_per_degree()
    assert small[0] == pytest.approx(floor) and all(b >= s for s, b in zip(small, large, strict=True))
    assert large[1] > small[1] > floor


def test_stitch_refines_a_detuned_model(scene):
    true_plant = qc.Plant.thesis()
    wrong = true_plant.replace(natural_frequency_hz=14.4 * 1.05, large_stroke_frequency_hz=16.1 * 1.05)
    tl = qc.Timeline.step(0, 6).replace(exposures=[(0.0, 0.004), (0.03, 0.034), (0.06, 0.064)])
    frames = [ev.render_view(scene, CAM, float(qc.simulate(true_plant, tl, w.start))) for w in tl.exposures]
    truth = placements_from_model(true_plant, tl, tl.exposures, CAM)
    plain = ev.stitch(frames, plant=wrong, timeline=tl, camera=CAM, anchor="start")
    refined = ev.stitch(frames, plant=wrong, timeline=tl, camera=CAM, anchor="start", refine=True,
                        canvas=plain.canvas)
    before = placement_error_px(plain.placements, truth, CAM, plain.canvas)
    after = placement_error_px(refined.placements, truth, CAM, plain.canvas)
    assert before.max() > 0.5 and after.max() < 0.2
    assert "refined" in refined.message and refined.predicted == plain.placements


def test_refinement_below_one_pixel_at_a_quarter_overlap():
    rng = np.random.default_rng(4)
    scene = (255 * ndi.gaussian_filter(rng.random((700, 1800)), 1.5)).astype(np.float32)
    tele = ev.Camera(320, 240, 600.0)                    # 29.9 deg field, frames 22 deg apart
    truth = [Placement(a) for a in (-22.0, 0.0, 22.0)]
    frames = [ev.render_view(scene, tele, p.pan_deg) for p in truth]
    guess = [truth[0], Placement(0.4), Placement(21.7)]
    canvas = Canvas.covering(guess, tele)
    fixed, steps = refine_placements(frames, guess, tele, canvas, band_deg=0.6, axes=("pan",),
                                     value_range=255.0)
    assert [round(s.overlap, 2) for s in steps[1:]] == [0.25, 0.22]
    assert placement_error_px(guess, truth, tele, canvas)[1:].min() > 3.0
    assert placement_error_px(fixed, truth, tele, canvas).max() < 1.0
