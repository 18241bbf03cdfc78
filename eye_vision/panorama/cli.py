"""``eye-vision panorama``: stitch frame files by the model or by known angles.

``eye-vision panorama FRAME... --timeline T.json [--plant P.yaml] -o pano.png`` places the
frames (files in exposure order, one per exposure of the timeline) by the predicted motion;
``--angles PAN[,TILT] ...`` gives known static angles instead.  The camera size is the
frames'; its focal length comes from ``--hfov`` or ``--focal-length-px``.  Registered on
the ``eye-vision`` parser by :func:`add_panorama_parser` (argparse stays at the CLI edge).
"""

from __future__ import annotations

import argparse
import math
import sys
import time

#: the choices of --blend and --projection, named here so the parser builds without the
#: library (OpenCV, scipy); tests pin them to eye_vision.panorama's BLENDS and PROJECTIONS
BLEND_NAMES = ("feather", "multiband", "none")
PROJECTION_NAMES = ("plane", "cylindrical", "spherical")

__all__ = ["add_panorama_parser", "deblur_options", "run_panorama"]


def _angle_pair(text: str) -> tuple[float, float]:
    parts = text.split(",")
    if len(parts) not in (1, 2):
        raise argparse.ArgumentTypeError(f"{text!r} must be PAN or PAN,TILT in degrees")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} must be PAN or PAN,TILT in degrees") from None
    return (values[0], values[1] if len(values) == 2 else 0.0)


def _nsr(text: str) -> float | str:
    """``--nsr``: a positive finite number or ``auto`` (estimated per frame)."""
    if text.strip().lower() == "auto":
        return "auto"
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} must be a positive number or 'auto'") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text!r} must be a positive number or 'auto'")
    return value


def _iterations(text: str) -> int:
    """``--iterations``: Richardson–Lucy iterations, an integer in [1, 1000]."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} must be an integer in [1, 1000]") from None
    if not 1 <= value <= 1000:
        raise argparse.ArgumentTypeError(f"{text!r} must be an integer in [1, 1000]")
    return value


def deblur_options(deblur: str | None, nsr: float | str | None, iterations: int | None) -> dict:
    """The ``deblur_options`` of :func:`~eye_vision.stitch` from ``--nsr`` / ``--iterations``,
    refusing an option the chosen ``--deblur`` method does not take.

    Examples
    --------
    >>> from eye_vision.panorama.cli import deblur_options
    >>> deblur_options("wiener", "auto", None), deblur_options("richardson_lucy", None, 25)
    ({'nsr': 'auto'}, {'iterations': 25})
    >>> deblur_options("sparse", 0.01, None)
    Traceback (most recent call last):
    ...
    ValueError: --nsr needs --deblur wiener (got --deblur sparse)
    """
    options: dict = {}
    if nsr is not None:
        if deblur != "wiener":
            raise ValueError(f"--nsr needs --deblur wiener (got --deblur {deblur})")
        options["nsr"] = nsr
    if iterations is not None:
        if deblur != "richardson_lucy":
            raise ValueError(f"--iterations needs --deblur richardson_lucy (got --deblur {deblur})")
        options["iterations"] = iterations
    return options


def _size(frame) -> str:
    """``"320x240 grey"`` / ``"320x240 with 3 channels"``: a frame's size for messages."""
    rows, cols = frame.shape[:2]
    channels = 1 if frame.ndim == 2 else frame.shape[2]
    return f"{cols}x{rows} " + ("grey" if channels == 1 else f"with {channels} channels")


def add_panorama_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``panorama`` subcommand to the ``eye-vision`` subparsers ``sub``.

    Examples
    --------
    >>> import argparse
    >>> from eye_vision.panorama.cli import add_panorama_parser
    >>> sub = argparse.ArgumentParser(prog="eye-vision").add_subparsers(dest="command")
    >>> args = add_panorama_parser(sub).parse_args(["a.png", "b.png", "--angles", "0", "5,1", "-o", "p.png"])
    >>> args.angles, args.blend
    ([(0.0, 0.0), (5.0, 1.0)], 'feather')
    """
    # the help is also in eye_vision.cli.COMMANDS (tests/test_startup.py checks they agree)
    p = sub.add_parser("panorama", help="stitch frames placed by the model (or by known angles)")
    p.add_argument("frames", nargs="+", help="frame images, in exposure order")
    source = p.add_mutually_exclusive_group(required=True)
    source.add_argument("--timeline", help="timeline JSON with one exposure per frame")
    source.add_argument("--angles", nargs="+", type=_angle_pair, metavar="PAN[,TILT]",
                        help="known static angles in degrees, one per frame")
    p.add_argument("--plant", help="plant YAML/JSON (default: the timeline's, else the thesis's)")
    p.add_argument("--axis", choices=("pan", "tilt"), default="pan",
                   help="the mechanism's rotation: pan (image columns) or tilt (rows)")
    p.add_argument("--hfov", type=float, default=60.0, help="horizontal field of view, deg (default 60)")
    p.add_argument("--focal-length-px", type=float, help="focal length in pixels (overrides --hfov)")
    p.add_argument("--deblur", choices=("wiener", "richardson_lucy", "sparse"),
                   help="deconvolve each frame with its predicted PSF first (with --timeline)")
    p.add_argument("--nsr", type=_nsr, help="Wiener regularisation: noise-to-signal ratio, a positive "
                   "number or 'auto' (estimated per frame; the default)")
    p.add_argument("--iterations", type=_iterations,
                   help="Richardson-Lucy iterations (default: the method's, 10)")
    p.add_argument("--anchor", choices=("auto", "start", "centroid"), default="auto",
                   help="model placement (default: start with --deblur, centroid without)")
    p.add_argument("--projection", choices=("auto",) + PROJECTION_NAMES, default="auto",
                   help="canvas surface (auto: chosen by the field swept)")
    p.add_argument("--blend", choices=BLEND_NAMES, default="feather",
                   help="blender; none pastes later frames over earlier ones")
    p.add_argument("--refine", action="store_true", help="correct placements by phase correlation")
    p.add_argument("--band-deg", type=float, help="largest refinement correction, deg "
                   "(default: from a 5%% frequency uncertainty; required with --angles)")
    p.add_argument("-o", "--output", required=True, help="panorama image (.png, .tif, .bmp)")
    p.set_defaults(run=run_panorama)
    return p


def run_panorama(args: argparse.Namespace) -> int:
    """Handler of ``eye-vision panorama`` (inputs checked before any work).

    Examples
    --------
    >>> from eye_vision.cli import main
    >>> main(["panorama", "a.png", "b.png", "--angles", "0", "-o", "pano.png"])  # checked first
    2
    """
    from eye_vision import image_files as files
    from eye_vision.camera import Camera
    from eye_vision.panorama.stitching import stitch
    from qcontrol.cli.support import load_timeline, plant_for_timeline

    out = files.check_output_path(args.output, files.IMAGE_SUFFIXES)
    if args.angles is not None and len(args.angles) != len(args.frames):
        raise ValueError(f"{len(args.frames)} frames but {len(args.angles)} --angles: one per frame")
    chosen = deblur_options(args.deblur, args.nsr, args.iterations)
    options: dict = {"projection": args.projection, "blend": args.blend, "refine": args.refine,
                     "band_deg": args.band_deg}
    if args.timeline is not None:
        timeline = load_timeline(args.timeline)
        if len(timeline.exposures) != len(args.frames):
            raise ValueError(f"{len(args.frames)} frames but the timeline has {len(timeline.exposures)} "
                             f"exposures: one frame file per exposure, in order")
        plant, origin = plant_for_timeline(timeline, args.plant)
        options.update(plant=plant, timeline=timeline, axis=args.axis, anchor=args.anchor)
        if args.deblur is not None:
            options.update(deblur=args.deblur, deblur_options=chosen)
    else:
        for flag, value in (("--plant", args.plant), ("--deblur", args.deblur)):
            if value is not None:
                raise ValueError(f"{flag} needs --timeline (known angles carry no motion)")
        if args.refine and args.band_deg is None:
            raise ValueError("--refine with --angles needs --band-deg")
        options["angles"] = args.angles
        origin = "given angles"
    frames = [files.read_image(path) for path in args.frames]
    rows, cols = frames[0].shape[:2]
    for path, frame in zip(args.frames, frames, strict=True):
        if frame.shape != frames[0].shape:
            raise ValueError(f"{path} is {_size(frame)} but {args.frames[0]} is {_size(frames[0])}: "
                             f"all frames must have one size and the same channels")
        if frame.dtype != frames[0].dtype:
            raise ValueError(f"{path} is {frame.dtype} but {args.frames[0]} is {frames[0].dtype}: "
                             f"all frames must have one bit depth")
    if args.focal_length_px is not None:
        camera = Camera(cols, rows, args.focal_length_px)
    else:
        if not 0 < args.hfov < 180:
            raise ValueError(f"--hfov {args.hfov} must be in (0, 180) degrees")
        camera = Camera.from_field_of_view(cols, rows, horizontal_fov_deg=args.hfov)
    start = time.perf_counter()

    def progress(done: int, total: int) -> None:
        if total >= 8 and (done == total or done % 4 == 0):
            print(f"  composited {done}/{total} frames", file=sys.stderr, flush=True)

    try:
        pano = stitch(frames, camera=camera, progress=progress, **options)
    except TypeError as error:      # wrong dtypes are bad input here
        raise ValueError(str(error)) from None
    files.write_image(out, pano.image)
    print(f"plant: {options['plant'].describe()} [{origin}]" if "plant" in options else f"placements: {origin}")
    print(f"{pano.message}; canvas {pano.canvas.shape[1]}x{pano.canvas.shape[0]} px "
          f"({time.perf_counter() - start:.2f} s)")
    for i, p in enumerate(pano.placements):
        print(f"frame {i}: pan {p.pan_deg:.4f} deg, tilt {p.tilt_deg:.4f} deg ({p.source})")
    print(f"wrote {out}")
    return 0
