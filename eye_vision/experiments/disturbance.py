"""§5.5: an unmodelled impulse disturbance — how far it moves the PSF and the panorama placement.

The dynamics-based methods predict the motion from the command alone (§3.3: "not
applicable to a system experiencing significant external disturbances").  Here a knock on
the mount at ``t_d`` adds the plant's impulse response to the commanded motion,

    θ_true(t) = θ_cmd(t) + I · ωₙ²/ω_d · e^{−ζωₙ(t−t_d)} sin(ω_d (t − t_d)),   t ≥ t_d,

(an impulse of ``I`` deg·s through the unit-gain 2nd-order model, eq 5), frames are
rendered from θ_true, and the PSF and placement are predicted from the undisturbed model.
Measured per impulse size:

* the PSF centroid shift (eq 30): centroid of the true path's PSF minus the predicted one's;
* the placement error of the frame: where eq 31 puts it from the model's PSF (start angle +
  centroid) minus where eq 31 puts it from the true path, in pixels at the image centre;
* for comparison, the content shift of the disturbed render against the undisturbed one by
  sub-pixel phase correlation: it locks onto the sharpest part of the blur, not its mean,
  so it is what an image-based refinement would see, not eq 31's centroid.

For small impulses both are linear in ``I`` with closed forms (small angles, eq 20): the
centroid moves by ``−f·(θ̄_d − θ_d(t₀))`` and the content by ``−f·θ̄_d`` (θ in radians),
where ``θ̄_d`` is the mean disturbance over the exposure — the integral of the impulse
response, i.e. the step response ``s``: ``θ̄_d = I·(s(t₁ − t_d) − s(t₀ − t_d))/(t₁ − t₀)``.
Model: the 2nd-order thesis plant (14.4 Hz, ζ 0.19) for the command and the knock.

Run: ``eye-vision experiment disturbance -o DIR``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from eye_vision.camera import Camera
from eye_vision.experiments.result import ExperimentResult
from qcontrol.plant import Plant
from qcontrol.simulate import Response

__all__ = ["KnockedFrame", "disturbance", "impulse_response_deg", "knocked_frame", "mean_disturbance_deg"]

#: peak camera deflections of the knocks tried, degrees
PEAKS_DEG = (0.01, 0.03, 0.1, 0.3, 1.0, 2.0)


def _mode(plant: Plant) -> tuple[float, float, float]:
    wn = 2 * math.pi * float(plant.natural_frequency_hz)
    zeta = float(plant.damping_ratio)
    return wn, zeta, wn * math.sqrt(1 - zeta**2)


def impulse_response_deg(plant: Plant, t, impulse_deg_s: float, at_s: float) -> np.ndarray:
    """The knock's angle at times ``t``: an impulse of ``impulse_deg_s`` deg·s at ``at_s``
    through the unit-gain 2nd-order mode of ``plant``.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from eye_vision.experiments.disturbance import impulse_response_deg
    >>> y = impulse_response_deg(qc.Plant.thesis(), [0.0, 0.01, 0.02], 0.001, at_s=0.005)
    >>> float(y[0]), bool(y[1] > 0)
    (0.0, True)
    """
    wn, zeta, wd = _mode(plant)
    tau = np.asarray(t, dtype=float) - at_s
    after = np.clip(tau, 0.0, None)
    return np.where(tau > 0, impulse_deg_s * wn**2 / wd * np.exp(-zeta * wn * after) * np.sin(wd * after), 0.0)


def _step_response(plant: Plant, tau: float) -> float:
    wn, zeta, wd = _mode(plant)
    if tau <= 0:
        return 0.0
    # eq 6 for one unit step
    ringing = math.cos(wd * tau) + zeta / math.sqrt(1 - zeta**2) * math.sin(wd * tau)
    return 1 - math.exp(-zeta * wn * tau) * ringing


def mean_disturbance_deg(plant: Plant, window: tuple[float, float], impulse_deg_s: float, at_s: float) -> float:
    """Mean of :func:`impulse_response_deg` over ``window``, in closed form (the impulse
    response integrates to the step response).

    Examples
    --------
    >>> import numpy as np, qcontrol as qc
    >>> from eye_vision.experiments.disturbance import impulse_response_deg, mean_disturbance_deg
    >>> p = qc.Plant.thesis(); t = np.linspace(0.02, 0.05, 300001)
    >>> exact = mean_disturbance_deg(p, (0.02, 0.05), 0.001, at_s=0.01)
    >>> bool(abs(exact - np.trapezoid(impulse_response_deg(p, t, 0.001, 0.01), t) / 0.03) < 1e-9)
    True
    """
    t0, t1 = window
    return impulse_deg_s * (_step_response(plant, t1 - at_s) - _step_response(plant, t0 - at_s)) / (t1 - t0)


def peak_per_impulse(plant: Plant) -> float:
    """Largest deflection (deg) of a 1 deg·s knock: at ``ω_d t = atan(√(1−ζ²)/ζ)``."""
    wn, zeta, wd = _mode(plant)
    t = math.atan2(math.sqrt(1 - zeta**2), zeta) / wd
    return wn**2 / wd * math.exp(-zeta * wn * t) * math.sin(wd * t)


@dataclass(frozen=True)
class KnockedFrame:
    """One frame with a knock: its PSFs, the measured shifts and their small-impulse predictions.

    Attributes
    ----------
    centroid_shift_px, centroid_predicted_px : float
        PSF centroid (columns) of the true path minus the model's; its closed form.
    placement_error_px, placement_predicted_px : float
        Eq 31 placement from the true path minus from the model (content columns at the image
        centre); its closed form.
    correlation_shift_px : float
        Content shift of the disturbed render against the undisturbed one (phase correlation,
        columns; ``nan`` without a scene).
    true_psf, model_psf : ndarray
        The kernels.

    Examples
    --------
    >>> import dataclasses
    >>> from eye_vision.experiments.disturbance import KnockedFrame
    >>> [f.name for f in dataclasses.fields(KnockedFrame)][:2]
    ['centroid_shift_px', 'centroid_predicted_px']
    """

    centroid_shift_px: float
    centroid_predicted_px: float
    placement_error_px: float
    placement_predicted_px: float
    correlation_shift_px: float
    true_psf: np.ndarray
    model_psf: np.ndarray


def _render(scene: np.ndarray, camera: Camera, angles_deg: np.ndarray) -> np.ndarray:
    """A frame integrated over the given instants' views (the renderer's model, eq 28)."""
    from eye_vision.render import render_view

    total = np.zeros((camera.height, camera.width) + scene.shape[2:], dtype=np.float64)
    for angle in angles_deg.tolist():
        total += render_view(scene, camera, angle).astype(np.float64)
    return total / angles_deg.size


def knocked_frame(plant: Plant, command, window: tuple[float, float], camera: Camera, *,
                  impulse_deg_s: float, at_s: float, scene: np.ndarray | None = None,
                  samples: int = 2001, render_samples: int = 192) -> KnockedFrame:
    """Predict, render and measure one exposure of ``command`` knocked at ``at_s``.

    Without ``scene`` nothing is rendered (``correlation_shift_px`` is ``nan``).

    Examples
    --------
    >>> import qcontrol as qc, eye_vision as ev
    >>> from eye_vision.experiments.disturbance import knocked_frame
    >>> p = qc.Plant.thesis()
    >>> k = knocked_frame(p, qc.saccade(p, 0, 4), (0.05, 0.083), ev.Camera(640, 480, 554.3),
    ...                   impulse_deg_s=2e-4, at_s=0.04)
    >>> bool(abs(k.centroid_shift_px - k.centroid_predicted_px) < 0.05 * abs(k.centroid_predicted_px))
    True
    """
    from skimage.registration import phase_cross_correlation

    from eye_vision.motion import ExposurePath
    from eye_vision.psf import psf_centroid, psf_from_path, psf_from_timeline

    t0, t1 = window
    response = Response(plant, command)
    t = np.linspace(t0, t1, samples)
    true = response.angle(t) + impulse_response_deg(plant, t, impulse_deg_s, at_s)
    weights = np.full(samples, 1.0)
    weights[[0, -1]] = 0.5
    weights /= weights.sum()
    rows, cols = camera.content_shift_px(true - true[0], 0.0)
    path = ExposurePath(t, weights, true, np.zeros_like(true), np.zeros_like(true) + rows, cols)
    true_psf = psf_from_path(path)
    model_psf = psf_from_timeline(plant, command, window, camera)
    shift = psf_centroid(true_psf)[1] - psf_centroid(model_psf)[1]
    mean = mean_disturbance_deg(plant, window, impulse_deg_s, at_s)
    start = float(impulse_response_deg(plant, t0, impulse_deg_s, at_s))
    f = camera.focal_length_px
    # eq 31: static angle = start angle + atan(centroid / f); content columns = -f tan(angle)
    model_start = float(response.angle(t0))
    model_angle = model_start + math.degrees(math.atan(-psf_centroid(model_psf)[1] / f))
    true_angle = float(true[0]) + math.degrees(math.atan(-psf_centroid(true_psf)[1] / f))
    placement = -f * (math.tan(math.radians(true_angle)) - math.tan(math.radians(model_angle)))
    predicted = -f * math.radians(mean)
    correlation = float("nan")
    if scene is not None:
        mid = t0 + (np.arange(render_samples) + 0.5) * (t1 - t0) / render_samples
        base = response.angle(mid)
        moved = _render(scene, camera, base + impulse_response_deg(plant, mid, impulse_deg_s, at_s))
        still = _render(scene, camera, base)
        grey = (lambda im: im.mean(axis=-1)) if scene.ndim == 3 else (lambda im: im)
        offset, _, _ = phase_cross_correlation(grey(still), grey(moved), upsample_factor=50)
        correlation = -float(offset[1])   # the shift that registers moved onto still, negated
    return KnockedFrame(float(shift), -f * math.radians(mean - start), placement, predicted, correlation,
                        true_psf, model_psf)


def _figure(peaks: Sequence[float], measured: dict[str, list[float]], predicted: dict[str, list[float]]):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 4), dpi=100)
    ax = fig.add_subplot()
    for (name, values), color in zip(measured.items(), ("tab:blue", "tab:red"), strict=True):
        ax.loglog(peaks, np.abs(values), "o", color=color, label=f"{name} (measured)")
        ax.loglog(peaks, np.abs(predicted[name]), "-", color=color, lw=1, label=f"{name} (small-impulse)")
    ax.axhline(1.0, color="grey", lw=0.6, ls="--")
    ax.set_xlabel("peak deflection of the knock [deg]")
    ax.set_ylabel("|shift| [px]")
    ax.set_title("§5.5: unmodelled knock vs predicted PSF and placement")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def disturbance(*, quick: bool = False, progress: Callable[[str], None] | None = None,
                peaks_deg: Sequence[float] | None = None) -> ExperimentResult:
    """The knock sweep on frame 2 of a 5-position scan (``quick``: QVGA, three sizes).

    Examples
    --------
    >>> from eye_vision.experiments.disturbance import disturbance
    >>> r = disturbance(quick=True)                                # doctest: +SKIP
    >>> r.columns[:2]                                              # doctest: +SKIP
    ('peak deflection deg', 'impulse deg s')
    """
    from eye_vision.experiments.panorama_sweep import make_sweep, panorama_scene
    from eye_vision.experiments.result import ExperimentResult as Result

    say = progress if progress is not None else (lambda message: None)
    peaks = tuple(peaks_deg) if peaks_deg is not None else ((0.03, 0.3, 2.0) if quick else PEAKS_DEG)
    width, height = (320, 240) if quick else (640, 480)
    camera = Camera.from_field_of_view(width, height, horizontal_fov_deg=50.0)
    sweep = make_sweep(levels=(0, 4, 8, 12, 16), camera=camera)
    plant, tl = sweep.plant, sweep.timeline
    first, second = tl.exposures[0], tl.exposures[1]
    at = first.end   # the knock lands as the first move starts
    window = (second.start, second.end)
    scene = panorama_scene()
    if quick:
        import cv2

        scene = cv2.resize(scene, (scene.shape[1] // 2, scene.shape[0] // 2), interpolation=cv2.INTER_AREA)
    columns = ("peak deflection deg", "impulse deg s", "psf centroid shift px", "small-impulse px",
               "placement error px", "small-impulse placement px", "phase-correlation shift px", "true psf",
               "model psf")
    rows, measured, predicted = [], {"PSF centroid": [], "placement": []}, {"PSF centroid": [], "placement": []}
    per_degree = peak_per_impulse(plant)
    images = {}
    for peak in peaks:
        impulse = peak / per_degree
        say(f"  disturbance: knock of {peak:g} deg peak at {at * 1e3:.0f} ms")
        k = knocked_frame(plant, tl, window, camera, impulse_deg_s=impulse, at_s=at, scene=scene)
        rows.append((peak, impulse, k.centroid_shift_px, k.centroid_predicted_px, k.placement_error_px,
                     k.placement_predicted_px, k.correlation_shift_px,
                     "{0}x{0}".format(k.true_psf.shape[0]), "{0}x{0}".format(k.model_psf.shape[0])))
        measured["PSF centroid"].append(k.centroid_shift_px)
        measured["placement"].append(k.placement_error_px)
        predicted["PSF centroid"].append(k.centroid_predicted_px)
        predicted["placement"].append(k.placement_predicted_px)
    images["shift"] = _figure(peaks, measured, predicted)
    one_px = next((p for p, r in zip(peaks, rows, strict=True) if abs(r[2]) >= 1.0), None)
    setup = (f"thesis plant (14.4 Hz, zeta 0.19), scan 0-4-8-12-16 with step moves (33 ms exposures, 20 ms "
             f"move slots); a knock (impulse through the 2nd-order mode) at {at * 1e3:.1f} ms, frame 2 "
             f"exposed [{window[0] * 1e3:.1f}, {window[1] * 1e3:.1f}] ms; {width}x{height} camera, 50 deg "
             f"field (f = {camera.focal_length_px:.1f} px); PSF and placement predicted from the undisturbed "
             "model; placement = eq 31 (start + PSF centroid); phase correlation (1/50 px) of noise-free "
             "renders, disturbed vs undisturbed")
    notes = ["the shifts grow linearly with the knock and follow the closed forms (small angles) until the "
             "knock's own motion is a sizeable part of the path",
             "the PSF centroid moves by 1 px for a knock of "
             + (f"about {one_px:g} deg peak" if one_px is not None else f"more than {max(peaks):g} deg peak")
             + "; §5.5's hammer (100 N) moved a firmly fixed frame negligibly, a vertically supported one "
               "by degrees (Figs 63-67)",
             "eq 31's placement error is the knock's mean over the exposure, which a ringing knock nearly "
             "averages out, while the PSF's shape (and the deblurring) is off by its whole excursion; phase "
             "correlation of the renders finds the sharp part of the blur instead of its mean"]
    return Result("disturbance", "Unmodelled impulse disturbance vs the predicted PSF and placement (§5.5)",
                  setup, columns, tuple(rows), images, tuple(notes))
