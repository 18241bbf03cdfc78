"""Benchmark: timeline PSF build, deconvolution speed vs scikit-image, quality on rendered frames.

Run: ``python benchmarks/bench_deblur.py`` (``--quick`` for fewer repeats, ``--only
psf|speed|budget|quality|nsr`` for one part).  Everything runs in one process; medians of repeated
runs are printed with the ratios to the peer.

* PSF build: ``ev.psf_from_timeline`` for a 33 ms exposure right after an MSDSVS saccade /
  a step starts, split into its parts (response set-up, path sampling, splat).
* Speed: ``ev.deconvolution_plan`` built once and applied per frame (Wiener, Richardson–Lucy
  10 iterations, sparse prior) on VGA and UVGA, grey and colour (skimage ``camera`` /
  ``astronaut`` resized and blurred by the saccade PSF), vs
  ``skimage.restoration.wiener`` / ``richardson_lucy`` on the same frame (unpadded, so the
  peer does less work than ours; scikit-image has no colour mode, so it runs per channel).
  Agreement at equal settings is tested in tests/test_vision_deblur.py (Wiener to 1e-5 on
  the same padded problem, Richardson–Lucy to 1e-4 away from the borders).
* Budget: the issue's per-frame limits (Wiener VGA colour 16 ms, RL VGA grey 60 ms,
  sparse VGA grey 150 ms) on rendered frames, the plans interleaved round by round.
* Quality (``/cyl``: deconvolved on the rotation's cylinder, ``camera=``): frames rendered
  with the true rotation homography (skimage ``camera`` grey,
  ``astronaut`` colour, bicubic-resized to 720 × 880 so the scene exceeds the VGA frame),
  PSNR gain of each method with the timeline PSF and with the renderer's own exact kernel
  (built here from the renderer's sample angles), and the gain in the outer 10 % band vs the
  interior.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time

import cv2
import numpy as np
from skimage import data, restoration

import eye_vision as ev
import qcontrol as qc
from eye_vision.deblur.grid import kernel_axes
from eye_vision.motion import exposure_path
from eye_vision.psf import psf_from_path

PLANT = qc.Plant.thesis()
# Thesis camera (Table 6: a 41 × 41 kernel at 49.99 °/s and 31 × 31 at 37.49 °/s over a
# 33 ms VGA exposure): q = 20 px for 1.65° and 15 px for 1.24°, i.e. f ≈ 694 px (≈ 12.1 px/°,
# 49.5° horizontal field of view).
VGA = ev.Camera(640, 480, 694.0)
UVGA = ev.Camera(1280, 960, 1388.0)
FRAME_S = 1 / 30
WINDOW = (0.0, FRAME_S)   # a 30 fps exposure opening as the move starts
MOTIONS = {"saccade": qc.saccade(PLANT, 0, 4), "step": qc.Timeline.step(0, 4)}
RENDER_SAMPLES = 512


def median_ms(function, repeats: int) -> float:
    function()   # warm-up (plans, caches, FFT twiddles)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def interleaved_ms(functions, repeats: int, fastest: list | None = None) -> list[float]:
    """Medians of ``functions`` run in turn, round after round: a load burst on this shared
    machine hits all of them alike, so their ratios stay fair.  ``fastest`` collects minima."""
    for function in functions:
        function()
    times = [[] for _ in functions]
    for _ in range(repeats):
        for function, bucket in zip(functions, times, strict=True):
            start = time.perf_counter()
            function()
            bucket.append(time.perf_counter() - start)
    if fastest is not None:
        fastest.extend(1e3 * min(bucket) for bucket in times)
    return [1e3 * statistics.median(bucket) for bucket in times]


def load() -> str:
    return "load average " + " ".join(f"{v:.2f}" for v in os.getloadavg()) + f" on {os.cpu_count()} CPUs"


def scene(name: str) -> np.ndarray:
    image = {"camera": data.camera, "astronaut": data.astronaut}[name]()
    return cv2.resize(image, (880, 720), interpolation=cv2.INTER_CUBIC)


def exact_kernel(pan_deg: np.ndarray, start_deg: float, camera: ev.Camera) -> np.ndarray:
    """The renderer's own kernel: its sample angles, equal weights, bilinear, no motion module."""
    shift = -camera.focal_length_px * np.tan(np.radians(pan_deg - start_deg))
    q = math.ceil(float(np.abs(shift).max()))
    kernel = np.zeros((2 * q + 1, 2 * q + 1))
    low = np.floor(shift).astype(int)
    frac = shift - low
    np.add.at(kernel[q], low + q, 1 - frac)
    np.add.at(kernel[q], np.minimum(low + q + 1, 2 * q), frac)
    return kernel / kernel.sum()


def _embed(kernel: np.ndarray, size: int) -> np.ndarray:
    """``kernel`` centred in a ``size × size`` zero array (both odd)."""
    out = np.zeros((size, size))
    start = (size - kernel.shape[0]) // 2
    out[start:start + kernel.shape[0], start:start + kernel.shape[1]] = kernel
    return out


def psnr(a: np.ndarray, b: np.ndarray, mask: np.ndarray | None = None) -> float:
    error = (a.astype(float) - b.astype(float)) ** 2
    return 10 * math.log10(255.0 ** 2 / float(error[mask].mean() if mask is not None else error.mean()))


def band_mask(shape: tuple[int, ...]) -> np.ndarray:
    rows, cols = shape[:2]
    mask = np.zeros((rows, cols), bool)
    br, bc = round(0.1 * rows), round(0.1 * cols)
    mask[:br] = mask[-br:] = True
    mask[:, :bc] = mask[:, -bc:] = True
    return mask if len(shape) == 2 else np.repeat(mask[..., None], shape[2], axis=2)


def bench_psf(repeats: int) -> None:
    print(f"\n## PSF build, 33 ms exposure at VGA (f = {VGA.focal_length_px} px), {load()}")
    print(f"{'motion':>8} {'kernel':>8} {'samples':>8} {'total [ms]':>11} {'response+path':>14} {'splat':>7}")
    for label, timeline in MOTIONS.items():
        kernel = ev.psf_from_timeline(PLANT, timeline, WINDOW, VGA)
        path = exposure_path(PLANT, timeline, WINDOW, VGA)
        total = median_ms(lambda t=timeline: ev.psf_from_timeline(PLANT, t, WINDOW, VGA), repeats * 20)
        sampling = median_ms(lambda t=timeline: exposure_path(PLANT, t, WINDOW, VGA), repeats * 20)
        splat = median_ms(lambda p=path: psf_from_path(p), repeats * 20)
        print(f"{label:>8} {kernel.shape[0]:>4}x{kernel.shape[1]:<3} {path.times.size:>8} {total:>11.3f} "
              f"{sampling:>14.3f} {splat:>7.3f}")


def _dc_free_identity(shape: tuple[int, int], psf: np.ndarray) -> np.ndarray:
    """Our identity regulariser as a transfer function for scikit-image (complex, so it is not
    taken as an impulse response): 1 but 0 at our DC, where our gain is exactly 1 — the zero
    frequency of the transformed axes (a pan kernel transforms the rows only: every row's mean)."""
    reg = np.ones((shape[0], shape[1] // 2 + 1), np.complex64)
    axes = kernel_axes(psf)
    reg[:, 0] = 0 if axes == (-1,) else reg[:, 0]
    reg[0, :] = 0 if axes == (-2,) else reg[0, :]
    reg[0, 0] = 0
    return reg


def _per_channel(function, image: np.ndarray) -> np.ndarray:
    """scikit-image has no colour mode: one call per channel (of a 0..1 float copy)."""
    x = image.astype(np.float32) / 255
    if x.ndim == 2:
        return function(x)
    return np.dstack([function(x[..., c]) for c in range(x.shape[2])])


def _skimage_wiener(image: np.ndarray, psf: np.ndarray, nsr: float) -> np.ndarray:
    reg = _dc_free_identity(image.shape[:2], psf)
    return _per_channel(lambda x: restoration.wiener(x, psf, balance=nsr, reg=reg, clip=False), image)


def _skimage_rl(image: np.ndarray, psf: np.ndarray, iterations: int) -> np.ndarray:
    return _per_channel(lambda x: restoration.richardson_lucy(x, psf, num_iter=iterations, clip=False), image)


def _padded(frame: np.ndarray, plan: ev.DeblurPlan) -> np.ndarray:
    """``frame`` mirror-padded exactly as ``plan`` pads it (channels last, uint8 kept)."""
    planes = frame[np.newaxis] if frame.ndim == 2 else np.moveaxis(frame, -1, 0)
    padded = plan.grid.pad_frame(planes, dtype=frame.dtype)
    return padded[0] if frame.ndim == 2 else np.moveaxis(padded, 0, -1)


def _crop(image: np.ndarray, plan: ev.DeblurPlan) -> np.ndarray:
    (r0, c0), rows, cols = plan.grid.offset, plan.grid.rows, plan.grid.cols
    return image[r0:r0 + rows, c0:c0 + cols]


def _inner_difference(ours: np.ndarray, theirs: np.ndarray, frame: np.ndarray,
                      margin: tuple[int, int]) -> float:
    """Largest |ours − theirs| (0..1 units) away from the borders, where ours is not clipped."""
    rows, cols = margin
    a = ours.astype(np.float64)[rows:ours.shape[0] - rows, cols:ours.shape[1] - cols] / 255
    b = theirs[rows:theirs.shape[0] - rows, cols:theirs.shape[1] - cols]
    inside = (a > frame.min() / 255) & (a < frame.max() / 255)
    return float(np.abs(a - b)[inside].max())


def bench_speed(repeats: int) -> None:
    print(f"\n## Deconvolution per frame, plan reused (saccade PSF, 30 fps), {load()}")
    print("Equal settings: Wiener nsr 0.02 (DC-free identity regulariser, given to scikit-image as a transfer")
    print("function); RL 10 iterations from a flat start, plain mirror boundary, both clip=False. 'equal' =")
    print("scikit-image on the frame mirror-padded as ours is, cropped: the same problem, |diff| = largest")
    print("difference away from the borders (0..1 units; RL: scikit-image convolves with zero boundaries")
    print("inside the pad, ours periodically, so they agree where the pad's influence died out). 'bare' =")
    print("scikit-image on the unpadded frame (less work than ours, ringing borders). 'ours default' = the")
    print("library's defaults (Wiener nsr='auto', 4k pad; RL blurry start, masked boundary, k pad).")
    print(f"{'size':>5} {'ch':>2} {'method':>16} {'kernel':>8} {'grid':>10} {'ours [ms]':>10} "
          f"{'equal [ms]':>11} {'ratio':>6} {'|diff|':>8} {'bare [ms]':>10} {'ratio':>6} {'ours default':>13}")
    for size, camera in (("VGA", VGA), ("UVGA", UVGA)):
        psf = ev.psf_from_timeline(PLANT, MOTIONS["saccade"], WINDOW, camera)
        for channels in (1, 3):
            picture = data.camera() if channels == 1 else data.astronaut()   # natural content
            sharp = cv2.resize(picture, (camera.width, camera.height), interpolation=cv2.INTER_CUBIC)
            # blurred by the PSF (filter2D correlates, so flip it): a blurry input, as in use
            frame = cv2.filter2D(sharp, -1, np.ascontiguousarray(psf[::-1, ::-1]).astype(np.float32),
                                 borderType=cv2.BORDER_REFLECT)
            for method in ("wiener", "richardson_lucy", "sparse"):
                if method == "wiener":
                    options = {"nsr": 0.02}
                    plan = ev.deconvolution_plan(psf, frame.shape, method=method, **options)
                    def equal(f=frame, p=plan, k=psf):
                        return _crop(_skimage_wiener(_padded(f, p), k, 0.02), p)
                    def bare(f=frame, k=psf):
                        return _skimage_wiener(f, k, 0.02)
                    rounds = repeats
                elif method == "richardson_lucy":
                    options = {"iterations": 10, "start": "flat", "boundary": "mirror"}
                    plan = ev.deconvolution_plan(psf, frame.shape, method=method, **options)
                    def equal(f=frame, p=plan, k=psf):
                        return _crop(_skimage_rl(_padded(f, p), k, 10), p)
                    def bare(f=frame, k=psf):
                        return _skimage_rl(f, k, 10)
                    rounds = max(repeats // 3, 3)
                else:
                    plan = ev.deconvolution_plan(psf, frame.shape, method=method)
                    (ours,) = interleaved_ms([lambda p=plan, f=frame: p(f)], repeats)
                    grid = "x".join(str(v) for v in plan.grid.shape)
                    print(f"{size:>5} {channels:>2} {method:>16} {psf.shape[0]:>4}x{psf.shape[1]:<3} "
                          f"{grid:>10} {ours:10.1f} {'-':>11} {'-':>6} {'-':>8} {'-':>10} {'-':>6} "
                          f"{ours:13.1f}")
                    continue
                default = ev.deconvolution_plan(psf, frame.shape, method=method)
                # the float frame for the comparison (uint8 output would round to 1/255)
                image = frame.astype(np.float32)
                margin = (0 if plan.grid.pad[0] == 0 else 3 * psf.shape[0], 3 * psf.shape[1])
                difference = _inner_difference(plan(image), equal(), frame, margin)
                ours, equal_ms, bare_ms, default_ms = interleaved_ms(
                    [lambda p=plan, f=frame: p(f), equal, bare, lambda p=default, f=frame: p(f)], rounds)
                grid = "x".join(str(v) for v in plan.grid.shape)
                print(f"{size:>5} {channels:>2} {method:>16} {psf.shape[0]:>4}x{psf.shape[1]:<3} {grid:>10} "
                      f"{ours:10.1f} {equal_ms:11.1f} {equal_ms / ours:6.1f} {difference:8.1e} {bare_ms:10.1f} "
                      f"{bare_ms / ours:6.1f} {default_ms:13.1f}")


def bench_budget(repeats: int) -> None:
    """The issue's per-frame budgets on rendered VGA frames, all plans interleaved round by round."""
    print(f"\n## Budgets on rendered VGA frames (saccade exposure, plans reused), {load()}")
    psf = ev.psf_from_timeline(PLANT, MOTIONS["saccade"], WINDOW, VGA)
    grey = ev.render_blurred(scene("camera"), VGA, PLANT, MOTIONS["saccade"], WINDOW, samples=256)
    colour = ev.render_blurred(scene("astronaut"), VGA, PLANT, MOTIONS["saccade"], WINDOW, samples=256)
    cases = [("Wiener, colour", colour, "wiener", 16.0), ("RL 10 it., grey", grey, "richardson_lucy", 60.0),
             ("sparse, grey", grey, "sparse", 150.0), ("Wiener, grey", grey, "wiener", float("nan"))]
    plans = [ev.deconvolution_plan(psf, frame.shape, method=method) for _, frame, method, _ in cases]
    fastest: list[float] = []
    medians = interleaved_ms([lambda p=p, f=c[1]: p(f) for p, c in zip(plans, cases, strict=True)],
                             repeats, fastest)
    print(f"{'case':>16} {'median [ms]':>12} {'min [ms]':>9} {'budget [ms]':>12}")
    for (label, _, _, budget), median, low in zip(cases, medians, fastest, strict=True):
        print(f"{label:>16} {median:12.1f} {low:9.1f} {budget:12.0f}")


def bench_quality() -> None:
    print(f"\n## Quality on rendered VGA frames (exposure {WINDOW[0]:.3f}-{WINDOW[1]:.4f} s), {load()}")
    print(f"{'scene':>9} {'motion':>7} {'method':>16} {'blurry dB':>9} {'gain dB':>8} {'exact-k':>8} "
          f"{'band':>6} {'inner':>6} {'gap':>5} {'time ms':>8}")
    for name in ("camera", "astronaut"):
        picture = scene(name)
        if name == "camera":
            picture = picture if picture.ndim == 2 else cv2.cvtColor(picture, cv2.COLOR_RGB2GRAY)
        for label, timeline in MOTIONS.items():
            blurry = ev.render_blurred(picture, VGA, PLANT, timeline, WINDOW, samples=RENDER_SAMPLES)
            start = float(qc.simulate(PLANT, timeline, WINDOW[0]))
            sharp = ev.render_view(picture, VGA, start)
            _, pan, _ = ev.sub_exposure_angles(PLANT, timeline, WINDOW, samples=RENDER_SAMPLES)
            k_exact = exact_kernel(pan, start, VGA)
            k_model = ev.psf_from_timeline(PLANT, timeline, WINDOW, VGA)
            size = max(k_model.shape[0], k_exact.shape[0])
            distance = np.abs(_embed(k_model, size) - _embed(k_exact, size)).sum()
            print(f"{name:>9} {label:>7} kernel {k_model.shape[0]}x{k_model.shape[1]}, L1 distance to the "
                  f"renderer's exact kernel {distance:.4f}")
            band = band_mask(sharp.shape)
            base = psnr(blurry, sharp)
            base_band, base_inner = psnr(blurry, sharp, band), psnr(blurry, sharp, ~band)
            gains = {}
            for method, camera in (("wiener", None), ("richardson_lucy", None), ("sparse", None),
                                   ("wiener", VGA), ("richardson_lucy", VGA), ("sparse", VGA)):
                started = time.perf_counter()
                out = ev.deblur(blurry, k_model, method=method, camera=camera)
                elapsed = 1e3 * (time.perf_counter() - started)
                exact = ev.deblur(blurry, k_exact, method=method, camera=camera)
                gain = psnr(out, sharp) - base
                band_gain = psnr(out, sharp, band) - base_band
                inner_gain = psnr(out, sharp, ~band) - base_inner
                gains[method, camera is not None] = gain
                shown = method if camera is None else method[:12] + "/cyl"
                print(f"{name:>9} {label:>7} {shown:>16} {base:9.2f} {gain:+8.3f} "
                      f"{psnr(exact, sharp) - base:+8.3f} {band_gain:+6.2f} {inner_gain:+6.2f} "
                      f"{inner_gain - band_gain:5.2f} {elapsed:8.0f}")
            for rectified in (False, True):
                best = max(gains["wiener", rectified], gains["richardson_lucy", rectified])
                shown = "sparse - best" + ("/cyl" if rectified else "")
                print(f"{'':>9} {'':>7} {shown:>16} {'':>9} {gains['sparse', rectified] - best:+8.2f}")


def _old_auto_nsr(channel: np.ndarray) -> float:
    """The estimate before this one, for comparison: Haar-HH MAD over every coefficient (zeros
    too) squared over the frame's variance, floored at 0.02."""
    x = channel[: channel.shape[0] // 2 * 2, : channel.shape[1] // 2 * 2].astype(np.float64)
    detail = np.abs(x[0::2, 0::2] - x[0::2, 1::2] - x[1::2, 0::2] + x[1::2, 1::2])
    sigma = float(np.median(detail)) * 0.5 / 0.6745
    return max(sigma ** 2 / float(np.var(x)), 0.02)


def bench_nsr() -> None:
    """Wiener's automatic NSR on rendered frames: noise estimate vs truth, old vs new NSR, PSNR."""
    from eye_vision.deblur.wiener import estimate_noise, estimate_nsr
    try:
        from skimage.restoration import estimate_sigma
        estimate_sigma(np.zeros((8, 8)) + np.arange(8))
    except ImportError:   # PyWavelets (dev extra) missing
        estimate_sigma = None
    print(f"\n## Automatic NSR on rendered VGA frames (G channel, 0..1 units), {load()}")
    print("sigma: true = std(noisy - noise-free render); ours = MAD of non-zero Haar HH; skimage =")
    print("estimate_sigma; PSNR [dB] of Wiener with the old estimate (a constant NSR, floored at 0.02), the")
    print("new automatic filter (N/S(f) = 0.01 |R|² + ratio |D|², ratio = sigma² / var(grad)), the best")
    print("fixed NSR")
    print(f"{'scene':>9} {'motion':>7} {'noise':>7} {'true':>7} {'ours':>7} {'skimage':>7} {'old NSR':>8} "
          f"{'ratio':>8} {'old dB':>7} {'new dB':>7} {'new-old':>7} {'best NSR':>8} {'best dB':>7}")
    sweep = (1e-3, 3e-3, 0.01, 0.02, 0.05, 0.1)
    gains = []
    for name in ("camera", "astronaut"):
        picture = scene(name)
        for label, timeline in MOTIONS.items():
            clean = ev.render_blurred(picture, VGA, PLANT, timeline, WINDOW, samples=256)
            sharp = ev.render_view(picture, VGA, float(qc.simulate(PLANT, timeline, WINDOW[0])))
            psf = ev.psf_from_timeline(PLANT, timeline, WINDOW, VGA)
            for noise_label, noise in (("none", None), ("default", ev.SensorNoise()),
                                       ("heavy", ev.SensorNoise(full_well=500.0, read_noise=8.0))):
                blurry = clean if noise is None else ev.render_blurred(
                    picture, VGA, PLANT, timeline, WINDOW, samples=256, noise=noise, seed=1)
                g = (blurry[..., 1] if blurry.ndim == 3 else blurry).astype(np.float32) / 255
                g0 = (clean[..., 1] if clean.ndim == 3 else clean).astype(np.float32) / 255
                peer = float(estimate_sigma(g)) if estimate_sigma is not None else float("nan")
                old, new = _old_auto_nsr(g), estimate_nsr(g[np.newaxis])
                old_db = psnr(ev.deblur(blurry, psf, nsr=old), sharp)
                new_db = psnr(ev.deblur(blurry, psf, nsr="auto"), sharp)
                fixed = {n: psnr(ev.deblur(blurry, psf, nsr=n), sharp) for n in sweep}
                best = max(fixed, key=fixed.get)
                gains.append(new_db - old_db)
                print(f"{name:>9} {label:>7} {noise_label:>7} {float(np.std(g - g0)):7.4f} "
                      f"{estimate_noise(g[np.newaxis]):7.4f} {peer:7.4f} {old:8.4f} {new:8.4f} {old_db:7.2f} "
                      f"{new_db:7.2f} {new_db - old_db:+7.2f} {best:8g} {fixed[best]:7.2f}")
    print(f"new - old: median {statistics.median(gains):+.2f} dB, min {min(gains):+.2f}, max {max(gains):+.2f}")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    parser.add_argument("--only", choices=("psf", "speed", "budget", "quality", "nsr"))
    args = parser.parse_args(argv)
    repeats = 5 if args.quick else 15
    if args.only in (None, "psf"):
        bench_psf(repeats)
    if args.only in (None, "speed"):
        bench_speed(repeats)
    if args.only in (None, "budget"):
        bench_budget(repeats)
    if args.only in (None, "quality"):
        bench_quality()
    if args.only in (None, "nsr"):
        bench_nsr()


if __name__ == "__main__":
    main()


# the suite's protocol (python -m benchmarks): (case, ours median s, peer median s, note)
def rows(quick: bool) -> list[tuple[str, float, float, str]]:
    psf = ev.psf_from_timeline(PLANT, MOTIONS["saccade"], WINDOW, VGA)
    sharp = cv2.resize(data.camera(), (VGA.width, VGA.height), interpolation=cv2.INTER_CUBIC)
    frame = cv2.filter2D(sharp, -1, np.ascontiguousarray(psf[::-1, ::-1]).astype(np.float32),
                         borderType=cv2.BORDER_REFLECT)
    cases = [("wiener", {"nsr": 0.02}, lambda f, p: _crop(_skimage_wiener(_padded(f, p), psf, 0.02), p))]
    if not quick:
        cases.append(("richardson_lucy", {"iterations": 10, "start": "flat", "boundary": "mirror"},
                      lambda f, p: _crop(_skimage_rl(_padded(f, p), psf, 10), p)))
    out = []
    for method, options, equal in cases:  # equal settings, as bench_speed's 'equal' column
        plan = ev.deconvolution_plan(psf, frame.shape, method=method, **options)
        ours_ms, peer_ms = interleaved_ms([lambda p=plan: p(frame), lambda p=plan, e=equal: e(frame, p)],
                                          2 if quick else 9)
        out.append((f"{method} VGA grey, saccade PSF {psf.shape[0]}x{psf.shape[1]}", ours_ms / 1e3,
                    peer_ms / 1e3, f"skimage.restoration.{method}, same settings, same mirror-padded grid"))
    return out
