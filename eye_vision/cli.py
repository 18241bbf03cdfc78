"""The ``eye-vision`` command (``main(argv) -> exit code``).

Subcommands
-----------
``motion TIMELINE.json --exposure START END``  predicted camera motion in an exposure
``camera --width W --height H --hfov DEG``     intrinsics and pixels per degree
``psf TIMELINE.json --exposure T0 T1 -o psf.npy|psf.png``          blur kernel of an exposure
``render SCENE.png TIMELINE.json --exposure T0 T1 -o blurry.png``  physically blurred frame
``deblur FRAME.png (--psf K.npy | --timeline T.json --exposure T0 T1) -o out.png``
``evaluate OUT.png REFERENCE.png [--text TRUTH]``                  every quality metric (+ OCR)
``experiment NAME|all -o DIR``                                      the thesis's experiments (PNGs + tables)
``panorama FRAME... (--timeline T.json | --angles PAN[,TILT]...) -o pano.png``   dynamics-based stitching

Every input is checked, and every output path validated, before any work; a bad one
exits with status 2 and one line ``eye-vision: error: ...``. Files are written atomically
(nothing half-written). Steps that may take more than a second report progress on stderr.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from qcontrol.cli import add_version
from qcontrol.cli.support import run_command

if TYPE_CHECKING:  # the commands import the library when they run: --help/--version stay light
    import numpy as np

    from eye_vision.camera import Camera
    from qcontrol.timeline import Exposure, Timeline

__all__ = ["main"]


_MAX_SIDE = 16384  # pixels: a frame side beyond this is a typo, not a camera (and would exhaust memory)


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (``eye-vision: error: ...``, exit 2), no usage dump."""

    def error(self, message: str):
        self.exit(2, f"eye-vision: error: {message}\n")


def _camera(args: argparse.Namespace) -> Camera:
    from eye_vision.camera import Camera

    for name in ("width", "height"):
        value = getattr(args, name)
        if not 1 <= value <= _MAX_SIDE:
            raise ValueError(f"--{name} {value} must be between 1 and {_MAX_SIDE} pixels")
    if args.focal_length_px is not None:
        return Camera(args.width, args.height, args.focal_length_px)
    return Camera.from_field_of_view(args.width, args.height, horizontal_fov_deg=args.hfov)


def _cmd_motion(args: argparse.Namespace) -> int:
    from eye_vision.motion import exposure_path
    from qcontrol.cli.support import plant_for_timeline

    timeline = _load_timeline(args.timeline)
    plant, origin = plant_for_timeline(timeline, args.plant)
    camera = _camera(args)
    if args.exposure:
        windows = [_window(args.exposure)]
    elif timeline.exposures:
        windows = list(timeline.exposures)
    else:
        raise ValueError("the timeline has no exposures; give --exposure START END (seconds)")
    print(f"plant: {plant.describe()} [{origin}]")
    print(f"camera: {camera.width}x{camera.height}, f = {camera.focal_length_px:.2f} px "
          f"({camera.pixels_per_degree():.3f} px/deg), axis {args.axis}")
    for window in windows:
        path = exposure_path(plant, timeline, window, camera, axis=args.axis)
        rows, cols = path.extent_px
        print(f"exposure [{window.start * 1e3:.3f}, {window.end * 1e3:.3f}] ms: angle "
              f"{path.angles_deg[0]:.4f} -> {path.angles_deg[-1]:.4f} deg, blur extent "
              f"{rows:.2f} rows x {cols:.2f} cols")
    return 0


def _progress(message: str) -> None:
    print(f"eye-vision: {message}", file=sys.stderr, flush=True)


def _load_timeline(path: str) -> Timeline:
    from qcontrol.timeline import Timeline

    src = Path(path)
    if not src.is_file():
        raise FileNotFoundError(2, "No such file", str(src))
    try:
        return Timeline.from_json(src.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise ValueError(f"{src}: not a timeline JSON file (not UTF-8 text)") from None
    except ValueError as exc:
        first = str(exc).splitlines()[0] if str(exc) else "not a timeline JSON file"
        raise ValueError(f"{src}: {first}") from None


def _window(values: Sequence[float] | None, timeline: Timeline | None = None) -> Exposure:
    from qcontrol.timeline import Exposure

    if values is None:
        if timeline is not None and len(timeline.exposures) == 1:
            return timeline.exposures[0]
        raise ValueError("--exposure START END is required (seconds)" if timeline is None or
                         not timeline.exposures else
                         f"the timeline has {len(timeline.exposures)} exposures; choose one with "
                         "--exposure START END (seconds)")
    try:
        return Exposure(*values)
    except ValueError as exc:
        raise ValueError(f"--exposure {values[0]!r} {values[1]!r}: {exc}") from None


def _read_frame(path: str) -> np.ndarray:
    """An image file as the commands take it (uint8 or uint16, grey or RGB), checked on load:
    any other pixel type (a signed or float TIFF) is one line naming the file, before any work."""
    from eye_vision import image_files as files

    image = files.read_image(path)
    if image.dtype.name not in ("uint8", "uint16"):
        raise ValueError(f"{path}: pixel type {image.dtype} is not supported (8- or 16-bit unsigned "
                         "images: uint8 or uint16)")
    if image.ndim not in (2, 3) or (image.ndim == 3 and image.shape[2] != 3) or min(image.shape[:2]) < 1:
        raise ValueError(f"{path}: image shape {image.shape} must be (rows, cols) grey or (rows, cols, 3) RGB")
    return image


def _kernel_from_timeline(args: argparse.Namespace, camera: Camera) -> tuple[np.ndarray, str]:
    from eye_vision.psf import psf_from_timeline
    from qcontrol.cli.support import plant_for_timeline

    timeline = _load_timeline(args.timeline)
    window = _window(args.exposure, timeline)
    plant, origin = plant_for_timeline(timeline, args.plant)
    kernel = psf_from_timeline(plant, timeline, window, camera, axis=args.axis)
    return kernel, (f"plant: {plant.describe()} [{origin}]; exposure [{window.start * 1e3:.3f}, "
                    f"{window.end * 1e3:.3f}] ms")


def _cmd_psf(args: argparse.Namespace) -> int:
    from eye_vision import image_files as files
    from eye_vision.psf import psf_centroid

    out = files.check_output_path(args.output, (".npy", *files.IMAGE_SUFFIXES))
    camera = _camera(args)
    kernel, note = _kernel_from_timeline(args, camera)
    files.write_kernel(out, kernel)
    rows, cols = psf_centroid(kernel)
    print(note)
    print(f"psf: {kernel.shape[0]}x{kernel.shape[1]} px, centre of gravity {rows:+.3f} rows "
          f"{cols:+.3f} cols from the exposure start (eq 30) -> {out}")
    return 0


def _cmd_render(args: argparse.Namespace) -> int:
    from eye_vision import image_files as files
    from eye_vision.render import SensorNoise, render_blurred, render_view
    from qcontrol.cli.support import plant_for_timeline
    from qcontrol.simulate import Response

    out = files.check_output_path(args.output, files.IMAGE_SUFFIXES)
    sharp_out = (files.check_output_path(args.sharp, files.IMAGE_SUFFIXES, what="--sharp")
                 if args.sharp else None)
    if sharp_out is not None and sharp_out.resolve() == out.resolve():
        raise ValueError(f"--sharp {sharp_out} must differ from -o {out}")
    camera = _camera(args)
    scene = _read_frame(args.scene)
    timeline = _load_timeline(args.timeline)
    window = _window(args.exposure, timeline)
    plant, origin = plant_for_timeline(timeline, args.plant)
    if args.seed is not None and not args.noise:
        raise ValueError("--seed needs --noise (it seeds the sensor noise)")
    noise = SensorNoise() if args.noise else None
    print(f"plant: {plant.describe()} [{origin}]")
    _progress(f"rendering a {camera.width}x{camera.height} frame over [{window.start * 1e3:.3f}, "
              f"{window.end * 1e3:.3f}] ms ...")
    start = time.perf_counter()
    blurry = render_blurred(scene, camera, plant, timeline, window, axis=args.axis, noise=noise,
                            seed=args.seed)
    files.write_image(out, blurry)
    _progress(f"rendered in {time.perf_counter() - start:.1f} s")
    print(f"blurry frame -> {out}")
    if sharp_out is not None:
        angle = float(Response(plant, timeline).angle(window.start))
        pan, tilt = (angle, 0.0) if args.axis == "pan" else (0.0, angle)
        files.write_image(sharp_out, render_view(scene, camera, pan, tilt))
        print(f"sharp frame at the exposure start ({angle:.4f} deg) -> {sharp_out}")
    return 0


def _deblur_options(args: argparse.Namespace) -> dict:
    options: dict = {}
    if args.nsr is not None:
        if args.method != "wiener":
            raise ValueError(f"--nsr applies to --method wiener, not {args.method}")
        if args.nsr != "auto":
            try:
                value = float(args.nsr)
            except ValueError:
                raise ValueError(f"--nsr {args.nsr!r} must be a positive number or 'auto'") from None
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"--nsr {args.nsr!r} must be a positive number or 'auto'")
            options["nsr"] = value
        else:
            options["nsr"] = "auto"
    if args.iterations is not None:
        if args.method != "richardson_lucy":
            raise ValueError(f"--iterations applies to --method richardson_lucy, not {args.method}")
        if args.iterations < 1:
            raise ValueError(f"--iterations {args.iterations} must be >= 1")
        options["iterations"] = args.iterations
    if args.weight is not None:
        if args.method != "sparse":
            raise ValueError(f"--weight applies to --method sparse, not {args.method}")
        if not (math.isfinite(args.weight) and args.weight > 0):
            raise ValueError(f"--weight {args.weight!r} must be a positive number")
        options["weight"] = args.weight
    return options


def _cmd_deblur(args: argparse.Namespace) -> int:
    from eye_vision import image_files as files
    from eye_vision.deblur import deblur

    out = files.check_output_path(args.output, files.IMAGE_SUFFIXES)
    if (args.psf is None) == (args.timeline is None):
        raise ValueError("give exactly one of --psf KERNEL or --timeline TIMELINE.json (with --exposure)")
    if args.psf is not None and args.exposure is not None:
        raise ValueError("--exposure belongs with --timeline, not --psf")
    if args.psf is not None and args.plane:
        raise ValueError("--plane belongs with --timeline (a --psf kernel is always used on the image plane)")
    options = _deblur_options(args)
    frame = _read_frame(args.frame)
    camera = _camera(args) if args.timeline else None
    if camera is not None and (camera.height, camera.width) != frame.shape[:2]:
        raise ValueError(f"{args.frame}: frame is {frame.shape[1]}x{frame.shape[0]} px but the camera is "
                         f"{camera.width}x{camera.height} (set --width/--height)")
    if args.psf is not None:
        kernel, note = files.read_kernel(args.psf), f"psf: {args.psf}"
    else:
        kernel, note = _kernel_from_timeline(args, camera)
    if kernel.shape[0] > frame.shape[0] or kernel.shape[1] > frame.shape[1]:
        raise ValueError(f"psf {kernel.shape[0]}x{kernel.shape[1]} is larger than the frame "
                         f"{frame.shape[0]}x{frame.shape[1]} (rows x cols)")
    print(note)
    _progress(f"deblurring {frame.shape[1]}x{frame.shape[0]} with {args.method} "
              f"(psf {kernel.shape[0]}x{kernel.shape[1]}) ...")
    start = time.perf_counter()
    # the camera is known with --timeline: on its cylinder a rotation blurs every column alike
    # (at the frame's edge the plane's blur is 1/cos² longer), measured in docs/vision.md
    cylinder = camera if camera is not None and not args.plane else None
    result = deblur(frame, kernel, method=args.method, camera=cylinder, axis=args.axis, **options)
    files.write_image(out, result)
    _progress(f"deblurred in {time.perf_counter() - start:.2f} s")
    where = "on the rotation's cylinder" if cylinder is not None else "on the image plane"
    print(f"deblurred frame ({args.method}, {where}) -> {out}")
    return 0


def _cmd_evaluate(args: argparse.Namespace) -> int:
    from eye_vision import ocr, quality

    image, reference = _read_frame(args.image), _read_frame(args.reference)
    if image.shape != reference.shape:
        raise ValueError(f"{args.image} is {image.shape} but {args.reference} is {reference.shape} "
                         "(rows, cols[, channels]); they must match")
    if args.text is not None and not args.text.strip():
        raise ValueError("--text must contain the characters expected in the image")
    for line in quality.evaluate(image, reference).lines():
        print(line)
    if args.text is None:
        print("ocr: not scored (give --text TRUTH, the text the image shows)")
        return 0
    reason = ocr.unavailable_reason()
    if reason is not None:
        print(f"ocr: skipped: {reason}")
        return 0
    _progress("reading both images with Tesseract ...")
    for label, picture in (("image", image), ("reference", reference)):
        text = ocr.read_text(picture)
        acc = ocr.character_accuracy(text, args.text)
        print(f"ocr ({label}): {acc.correct}/{acc.total} characters ({acc.rate:.0%}), "
              f"{acc.inaccurate} inaccurate: {text!r}")
    return 0


def _cmd_experiment(args: argparse.Namespace) -> int:
    from eye_vision import experiments

    names = list(experiments.EXPERIMENTS) if args.name == "all" else [args.name]
    if args.name != "all" and args.name not in experiments.EXPERIMENTS:
        raise ValueError(f"experiment {args.name!r} must be 'all' or one of "
                         f"{', '.join(experiments.EXPERIMENTS)}")
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise ValueError(f"-o {out}: exists and is not a directory")
    if not out.parent.is_dir():
        raise ValueError(f"-o {out}: directory {out.parent} does not exist")
    if not os.access(out if out.is_dir() else out.parent, os.W_OK):
        raise ValueError(f"-o {out}: not writable")
    out.mkdir(exist_ok=True)
    for name in names:
        start = time.perf_counter()
        _progress(f"experiment {name} ...")
        result = experiments.EXPERIMENTS[name](quick=args.quick, progress=_progress)
        paths = experiments.write_result(result, out)
        _progress(f"experiment {name} done in {time.perf_counter() - start:.1f} s")
        print(f"{name}: {len(paths)} files -> {out / (name + '.md')}")
    return 0


def _cmd_camera(args: argparse.Namespace) -> int:
    camera = _camera(args)
    print(f"size: {camera.width} x {camera.height} px; principal point "
          f"(col {camera.principal_point[0]:.1f}, row {camera.principal_point[1]:.1f})")
    print(f"focal length: {camera.focal_length_px:.3f} px; {camera.pixels_per_degree():.4f} px/deg")
    return 0


#: every subcommand and its one-line help, in ``--help`` order: the one table the full parser
#: takes its help from, so ``eye-vision --help`` is printed without importing the library
COMMANDS = {
    "motion": "predicted camera motion during exposures",
    "camera": "camera intrinsics",
    "psf": "blur kernel of an exposure, from the timeline",
    "render": "physically blurred frame of a scene image",
    "deblur": "non-blind deconvolution with a known PSF",
    "evaluate": "quality of an image against its sharp reference",
    "experiment": "run the thesis's single-frame experiments",
    "panorama": "stitch frames placed by the model (or by known angles)",
}
_DESCRIPTION = "Dynamics-based vision for the camera eye."


def _top_parser() -> argparse.ArgumentParser:
    """The top level alone: subcommand names and helps, no library imported."""
    parser = _Parser(prog="eye-vision", description=_DESCRIPTION)
    add_version(parser, "eye-vision")
    sub = parser.add_subparsers(dest="command", required=True)
    for name, text in COMMANDS.items():
        sub.add_parser(name, help=text)
    return parser


#: the deconvolution methods ``deblur --method`` offers: ``eye_vision.deblur.METHODS``, named
#: here so that building the parser does not import the deconvolution code (and scipy);
#: tests/test_startup.py pins the two equal
DEBLUR_METHODS = ("wiener", "richardson_lucy", "sparse")


def _parser(command: str | None = None) -> argparse.ArgumentParser:
    """The full parser; with ``command`` given, a subcommand whose arguments need a heavy
    import (``panorama``) is only named unless it is that command."""
    parser = _Parser(prog="eye-vision", description=_DESCRIPTION)
    add_version(parser, "eye-vision")
    sub = parser.add_subparsers(dest="command", required=True)

    def camera_args(p: argparse.ArgumentParser) -> None:
        p.add_argument("--width", type=int, default=640, help="columns (default 640)")
        p.add_argument("--height", type=int, default=480, help="rows (default 480)")
        p.add_argument("--hfov", type=float, default=60.0, help="horizontal field of view, deg")
        p.add_argument("--focal-length-px", type=float, help="focal length in pixels (overrides --hfov)")

    p = sub.add_parser("motion", help=COMMANDS["motion"])
    p.add_argument("timeline", help="timeline JSON")
    p.add_argument("--exposure", type=float, nargs=2, metavar=("START", "END"),
                   help="window in seconds (default: the timeline's exposures)")
    p.add_argument("--axis", choices=("pan", "tilt"), default="pan",
                   help="the mechanism's rotation: pan (image columns) or tilt (rows)")
    p.add_argument("--plant", help="plant YAML/JSON (default: the timeline's, else the thesis's)")
    camera_args(p)
    p.set_defaults(run=_cmd_motion)

    p = sub.add_parser("camera", help=COMMANDS["camera"])
    camera_args(p)
    p.set_defaults(run=_cmd_camera)

    def motion_args(p: argparse.ArgumentParser) -> None:
        p.add_argument("--exposure", type=float, nargs=2, metavar=("T0", "T1"),
                       help="exposure window in seconds (default: the timeline's only exposure)")
        p.add_argument("--axis", choices=("pan", "tilt"), default="pan",
                       help="the mechanism's rotation: pan (image columns) or tilt (rows)")
        p.add_argument("--plant", help="plant YAML/JSON (default: the timeline's, else the thesis's)")

    p = sub.add_parser("psf", help=COMMANDS["psf"])
    p.add_argument("timeline", help="timeline JSON")
    motion_args(p)
    p.add_argument("-o", "--output", required=True, help="psf.npy (exact float64) or psf.png (picture)")
    camera_args(p)
    p.set_defaults(run=_cmd_psf)

    p = sub.add_parser("render", help=COMMANDS["render"])
    p.add_argument("scene", help="scene image (seen at angle 0 with the camera's focal length)")
    p.add_argument("timeline", help="timeline JSON (the true motion)")
    motion_args(p)
    p.add_argument("--noise", action="store_true", help="add shot + read noise and 8-bit quantisation")
    p.add_argument("--seed", type=int, help="noise seed (with --noise)")
    p.add_argument("--sharp", help="also write the sharp frame at the exposure start (ground truth)")
    p.add_argument("-o", "--output", required=True, help="blurry frame (.png, .tif, .bmp)")
    camera_args(p)
    p.set_defaults(run=_cmd_render)

    p = sub.add_parser("deblur", help=COMMANDS["deblur"])
    p.add_argument("frame", help="blurry frame image")
    p.add_argument("--psf", help="kernel file (.npy from `psf`, or a kernel picture)")
    p.add_argument("--timeline", help="timeline JSON: build the PSF from the dynamics")
    motion_args(p)
    p.add_argument("--method", choices=DEBLUR_METHODS, default="wiener", help="deconvolution method")
    p.add_argument("--nsr", help="Wiener noise-to-signal ratio, or 'auto' (default: the method's)")
    p.add_argument("--iterations", type=int, help="Richardson-Lucy iterations (default: the method's)")
    p.add_argument("--weight", type=float, help="sparse prior: data weight lambda (default: the method's)")
    p.add_argument("--plane", action="store_true",
                   help="with --timeline: deconvolve on the image plane (default: on the rotation's cylinder, "
                        "where the camera is known and one kernel fits the whole frame)")
    p.add_argument("-o", "--output", required=True, help="deblurred frame (.png, .tif, .bmp)")
    camera_args(p)
    p.set_defaults(run=_cmd_deblur)

    p = sub.add_parser("evaluate", help=COMMANDS["evaluate"])
    p.add_argument("image", help="image to judge (e.g. a deblurred frame)")
    p.add_argument("reference", help="sharp reference image of the same size")
    p.add_argument("--text", help="the text in the image: scores Tesseract OCR character accuracy")
    p.set_defaults(run=_cmd_evaluate)

    p = sub.add_parser("experiment", help=COMMANDS["experiment"])
    p.add_argument("name", help="experiment name, or 'all'")
    p.add_argument("-o", "--output", required=True, help="output directory (created if missing)")
    p.add_argument("--quick", action="store_true", help="smaller frames / fewer cases (for tests)")
    p.set_defaults(run=_cmd_experiment)
    if command in (None, "panorama"):
        from eye_vision.panorama.cli import add_panorama_parser  # the `panorama` subcommand

        add_panorama_parser(sub)
    else:
        sub.add_parser("panorama", help=COMMANDS["panorama"])
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``eye-vision`` console script; returns the exit status.

    Examples
    --------
    >>> from eye_vision.cli import main
    >>> main(["camera", "--width", "640", "--height", "480", "--hfov", "60"])
    size: 640 x 480 px; principal point (col 319.5, row 239.5)
    focal length: 554.256 px; 9.6746 px/deg
    0
    """
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        if not args or args[0].startswith("-"):  # --help, --version, no subcommand: stay light
            _top_parser().parse_args(args)
        return run_command("eye-vision", _parser(args[0]), args)
    except SystemExit as stop:  # argparse's usage errors (already one line) and --help
        return stop.code if isinstance(stop.code, int) else 2
    except KeyboardInterrupt:  # Ctrl-C: stop cleanly; atomic writes leave no partial files
        print("eye-vision: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
