"""Benchmark: dynamics-based stitching per frame vs OpenCV's feature-based stitcher.

Run: ``python benchmarks/bench_panorama.py [--frames N] [--repeats R]``.  For VGA
(640x480) and UVGA (1280x960) colour frames of the §5.4 sweep (step moves, ~37 °/s during
the 33 ms exposures) it prints the median time per frame of

* warp + blend: :class:`eye_vision.panorama.Compositor` ``add`` for every frame plus the
  final panorama, divided by the frame count (thesis Tables 9-10: 28.9 ms CPU / 11.1 ms GPU
  per VGA frame; target here <= 10 ms) — feather with linear (the default) and cubic
  warps, multi-band, and a preview after every frame (incremental mode); against the
  previous implementation, kept here as the peer: ``cv2.detail.FeatherBlender`` fed int16
  frames scaled by a gain, linear warp, the whole canvas normalised at the end;
* the Wiener pipeline per frame: PSF from the timeline, deconvolution plan, deblurring
  (mirror padding), warp + blend (target <= 33 ms, 30 fps) — on the image plane (the
  thesis) and on the cylinder around the pan axis (``ev.stitch``'s default);
* warp + blend with refinement (registration against the previous frame);
* ``cv2.Stitcher`` (PANORAMA) on the same frames in the same process, per frame,

and the ratios of the previous implementation and of the stitcher to each (> 1: this is
faster).  Frames are rendered first (not timed).  ``--threads N`` sets
``cv2.setNumThreads`` (default: OpenCV's own, one per core).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import cv2
import numpy as np

from eye_vision.camera import Camera
from eye_vision.deblur import deconvolution_plan
from eye_vision.experiments.panorama_sweep import DEBLUR_OPTIONS, make_sweep, panorama_scene
from eye_vision.panorama import Canvas, Compositor, placements_from_model
from eye_vision.panorama.peer import feature_stitch
from eye_vision.panorama.refinement import model_band_deg, refine_placements
from eye_vision.panorama.warping import warp_tile
from eye_vision.psf import psf_from_timeline
from eye_vision.render import SensorNoise, render_blurred


def previous_feather(frames, plan, camera) -> np.ndarray:
    """The previous implementation (the peer): linear warp, frames scaled to int16 by a gain
    sized for the overlap, ``cv2.detail.FeatherBlender``, then back to uint8."""
    canvas = Canvas.covering(plan, camera)
    gain = 32767.0 / (1.1 * 255.0 * (canvas.max_overlap(plan, camera) + 1))
    blender = cv2.detail.FeatherBlender(0.02)
    blender.prepare((0, 0, canvas.roi[2], canvas.roi[3]))
    warper = canvas.warper()
    for frame, placement in zip(frames, plan, strict=True):
        tile = warp_tile(frame, placement, camera, canvas, warper, interpolation="linear")
        blender.feed(cv2.multiply(tile.image, (gain,) * 3 + (0.0,), dtype=cv2.CV_16S), tile.mask, tile.corner)
    blended, mask = blender.blend(None, None)
    image = np.clip(np.rint(blended.astype(np.float32) / np.float32(gain)), 0, 255).astype(np.uint8)
    image[mask == 0] = 0
    return image


def median_seconds(function, repeats: int) -> tuple[float, float, float]:
    """Median wall-clock, median process CPU and fastest wall-clock seconds of ``function()``
    (CPU time sums OpenCV's threads; on a loaded machine it shows the work done, the median
    wall time the waiting too, and the fastest run what a quiet machine would see)."""
    wall, cpu = [], []
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        function()
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    return statistics.median(wall), statistics.median(cpu), min(wall)


def run_size(width: int, height: int, n_frames: int, repeats: int) -> None:
    camera = Camera.from_field_of_view(width, height, horizontal_fov_deg=50.0)
    levels = tuple(range(0, 2 * n_frames, 2)) if 2 * (n_frames - 1) <= 16 else None
    if levels is None:
        raise SystemExit(f"--frames {n_frames}: at most 9 positions fit the 16-level stroke")
    sweep = make_sweep(levels=levels, camera=camera)
    scale = width / 640
    scene = panorama_scene()
    scene = cv2.resize(scene, (int(scene.shape[1] * scale), int(scene.shape[0] * scale)),
                       interpolation=cv2.INTER_CUBIC)
    tl, plant, windows = sweep.timeline, sweep.plant, sweep.timeline.exposures
    frames = [render_blurred(scene, camera, plant, tl, w, samples=48, noise=SensorNoise(), seed=i)
              for i, w in enumerate(windows)]
    start_plan = placements_from_model(plant, tl, windows, camera, anchor="start")
    centroid_plan = placements_from_model(plant, tl, windows, camera, anchor="centroid")
    n = len(frames)

    def warp_blend(blend: str = "feather", interpolation: str = "linear", preview: bool = False):
        comp = Compositor.for_plan(centroid_plan, camera, dtype=np.uint8, channels=3, blend=blend,
                                   interpolation=interpolation)
        for frame, placement in zip(frames, centroid_plan, strict=True):
            comp.add(frame, placement)
            if preview:
                comp.panorama()
        return comp.panorama()

    def wiener_pipeline(rectify: bool, interpolation: str = "linear"):
        surface = {"camera": camera, "axis": "pan"} if rectify else {}
        comp = Compositor.for_plan(start_plan, camera, dtype=np.uint8, channels=3, interpolation=interpolation)
        for frame, window, placement in zip(frames, windows, start_plan, strict=True):
            psf = psf_from_timeline(plant, tl, window, camera)                              # PSF
            plan = deconvolution_plan(psf, frame.shape, **surface, **DEBLUR_OPTIONS)         # deblur
            comp.add(frame, placement, deblur=plan)                                         # warp + blend
        return comp.panorama()

    band = model_band_deg(plant, tl, windows, camera, anchor="centroid")

    def refined():
        comp = Compositor.for_plan(centroid_plan, camera, dtype=np.uint8, channels=3)
        placed, _ = refine_placements(frames, centroid_plan, camera, comp.canvas, band_deg=band,
                                      axes=("pan",), value_range=255.0)
        for frame, placement in zip(frames, placed, strict=True):
            comp.add(frame, placement)
        return comp.panorama()

    peer_status = feature_stitch(frames).message
    previous = median_seconds(lambda: previous_feather(frames, centroid_plan, camera), repeats)
    results = {
        "previous: FeatherBlender int16, linear": previous,
        "warp + feather, linear (default)": median_seconds(lambda: warp_blend(), repeats),
        "warp + feather, cubic": median_seconds(lambda: warp_blend(interpolation="cubic"), repeats),
        "  linear + a preview after every frame": median_seconds(lambda: warp_blend(preview=True), repeats),
        "warp + multi-band (5 bands), linear": median_seconds(lambda: warp_blend("multiband"), repeats),
        "PSF + Wiener (plane) + warp + feather": median_seconds(lambda: wiener_pipeline(False), repeats),
        "  Wiener on the cylinder (default)": median_seconds(lambda: wiener_pipeline(True), repeats),
        "refinement + warp + feather": median_seconds(refined, repeats),
        "cv2.Stitcher PANORAMA": median_seconds(lambda: feature_stitch(frames), max(1, repeats // 3)),
    }
    peer = results["cv2.Stitcher PANORAMA"][0]
    print(f"\n{width}x{height}, {n} frames (mean rate {sweep.mean_rate_deg_s:.1f} deg/s in exposure); "
          f"cv2.Stitcher: {peer_status}; load average {os.getloadavg()[0]:.2f}")
    print(f"{'per frame':<40} {'median wall [ms]':>17} {'fps':>7} {'CPU [ms]':>9} {'fastest [ms]':>13} "
          f"{'previous / this':>16} {'stitcher / this':>16}")
    for name, (wall, cpu, fastest) in results.items():
        print(f"{name:<40} {wall / n * 1e3:>17.2f} {n / wall:>7.1f} {cpu / n * 1e3:>9.2f} "
              f"{fastest / n * 1e3:>13.2f} {previous[0] / wall:>15.2f}x {peer / wall:>15.1f}x")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=9, help="frames per sweep (<= 9)")
    parser.add_argument("--repeats", type=int, default=9, help="repetitions per measurement")
    parser.add_argument("--threads", type=int, help="cv2.setNumThreads (default: OpenCV's)")
    parser.add_argument("--sizes", default="vga,uvga", help="comma-separated: vga, uvga")
    args = parser.parse_args()
    if args.threads is not None:
        cv2.setNumThreads(args.threads)
    print(f"OpenCV {cv2.__version__}, {cv2.getNumThreads()} threads")
    sizes = {"vga": (640, 480), "uvga": (1280, 960)}
    for name in args.sizes.split(","):
        run_size(*sizes[name], args.frames, args.repeats)


if __name__ == "__main__":
    main()


# the suite's protocol (python -m benchmarks): (case, ours median s, peer median s, note)
def rows(quick: bool) -> list[tuple[str, float, float, str]]:
    camera = Camera.from_field_of_view(640, 480, horizontal_fov_deg=50.0)
    n_frames = 3 if quick else 9
    sweep = make_sweep(levels=tuple(range(0, 2 * n_frames, 2)), camera=camera)
    scene = panorama_scene()
    tl, plant, windows = sweep.timeline, sweep.plant, sweep.timeline.exposures
    frames = [render_blurred(scene, camera, plant, tl, w, samples=16 if quick else 48,
                             noise=SensorNoise(), seed=i) for i, w in enumerate(windows)]
    plan = placements_from_model(plant, tl, windows, camera, anchor="centroid")

    def ours():
        comp = Compositor.for_plan(plan, camera, dtype=np.uint8, channels=3, blend="feather")
        for frame, placement in zip(frames, plan, strict=True):
            comp.add(frame, placement)
        return comp.panorama()

    repeats = 1 if quick else 5
    wall_ours = median_seconds(ours, repeats)[0]
    wall_peer = median_seconds(lambda: feature_stitch(frames), repeats)[0]
    status = feature_stitch(frames).message
    return [(f"VGA sweep of {n_frames} frames, warp + feather", wall_ours, wall_peer,
             f"cv2.Stitcher PANORAMA on the same frames ({status})")]
