"""The ``eye-vision`` command (``main(argv) -> exit code``).

Subcommands
-----------
``motion TIMELINE.json --exposure START END``  predicted camera motion in an exposure
``camera --width W --height H --hfov DEG``     intrinsics and pixels per degree
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING

from qcontrol.cli import add_version
from qcontrol.cli.support import run_command

if TYPE_CHECKING:  # the library is imported by the commands, so --help/--version stay light
    from eye_vision.camera import Camera

__all__ = ["main"]


def _camera(args: argparse.Namespace) -> Camera:
    from eye_vision.camera import Camera

    if args.focal_length_px is not None:
        return Camera(args.width, args.height, args.focal_length_px)
    return Camera.from_field_of_view(args.width, args.height, horizontal_fov_deg=args.hfov)


def _cmd_motion(args: argparse.Namespace) -> int:
    from eye_vision.motion import exposure_path
    from qcontrol.cli.support import load_timeline, plant_for_timeline
    from qcontrol.timeline import Exposure

    timeline = load_timeline(args.timeline)
    plant, origin = plant_for_timeline(timeline, args.plant)
    camera = _camera(args)
    if args.exposure:
        windows = [Exposure(*args.exposure)]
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


def _cmd_camera(args: argparse.Namespace) -> int:
    camera = _camera(args)
    print(f"size: {camera.width} x {camera.height} px; principal point "
          f"(col {camera.principal_point[0]:.1f}, row {camera.principal_point[1]:.1f})")
    print(f"focal length: {camera.focal_length_px:.3f} px; {camera.pixels_per_degree():.4f} px/deg")
    return 0


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="eye-vision",
                                     description="Dynamics-based vision for the camera eye.")
    add_version(parser, "eye-vision")
    sub = parser.add_subparsers(dest="command", required=True)

    def camera_args(p: argparse.ArgumentParser) -> None:
        p.add_argument("--width", type=int, default=640, help="columns (default 640)")
        p.add_argument("--height", type=int, default=480, help="rows (default 480)")
        p.add_argument("--hfov", type=float, default=60.0, help="horizontal field of view, deg")
        p.add_argument("--focal-length-px", type=float, help="focal length in pixels (overrides --hfov)")

    p = sub.add_parser("motion", help="predicted camera motion during exposures")
    p.add_argument("timeline", help="timeline JSON")
    p.add_argument("--exposure", type=float, nargs=2, metavar=("START", "END"),
                   help="window in seconds (default: the timeline's exposures)")
    p.add_argument("--axis", choices=("pan", "tilt"), default="pan")
    p.add_argument("--plant", help="plant YAML/JSON (default: the timeline's, else the thesis's)")
    camera_args(p)
    p.set_defaults(run=_cmd_motion)

    p = sub.add_parser("camera", help="camera intrinsics")
    camera_args(p)
    p.set_defaults(run=_cmd_camera)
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
    return run_command("eye-vision", _parser(), argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
