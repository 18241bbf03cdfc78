"""Scan planning (§5.1, Figs 52–54): the shortest scan whose frames meet a blur bound.

The camera runs on a frame clock (exposures open only at multiples of ``frame_period_s``).
Frame 0 is taken at rest; every move starts when the previous exposure ends, and for each
move every allowed method (MSDSVS with the fewest switches, the time-optimal MSDSVS,
a plain step) is tried: the next frame is the first clock tick whose exposure meets the
bound — content motion at most ``max_blur_px`` (peak to peak, eq 20), and, if given, an
``accept(timeline, exposure)`` test such as a minimum image quality after deblurring.
The method giving the earliest such frame is kept (ties: fewer switches, then the order
given), its residual motion carried into the later moves.  The plan is greedy, move by
move: optimal for each move given the ones before it, and globally whenever the moves
leave no residual vibration (MSDSVS).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from eye_vision.camera import Camera
from eye_vision.motion import exposure_path
from qcontrol.plant import Plant
from qcontrol.synth import get_method
from qcontrol.synth.base import SaccadeTask, ScanTask
from qcontrol.synth.scan import scan_plant
from qcontrol.timeline import Exposure, Timeline

__all__ = ["MOVE_METHODS", "ScanPlan", "plan_scan"]

#: Per-move choices: name -> (registered synthesis method, options).
MOVE_METHODS = {
    "msdsvs": ("msdsvs", {"objective": "min_switches"}),
    "time_optimal": ("msdsvs", {"objective": "min_time"}),
    "step": ("step", {}),
}


@dataclass(frozen=True, eq=False)
class ScanPlan:
    """Outcome of :func:`plan_scan`.

    Attributes
    ----------
    timeline : Timeline or None
        The scan command with one exposure per position (``None`` on failure).
    success : bool
        Whether every frame met the bound.
    message : str
        What was achieved, or which move found no frame and what to relax.
    move_methods : tuple of str
        The method chosen for each move.
    frame_ticks : tuple of int
        Clock tick at which each exposure opens.
    blur_px : tuple of float
        Content motion (peak to peak, px) during each exposure.

    Examples
    --------
    >>> from eye_vision.panorama.planning import ScanPlan
    >>> ScanPlan(None, False, "no frame meets the bound").total_time_s
    nan
    """

    timeline: Timeline | None
    success: bool
    message: str
    move_methods: tuple[str, ...] = ()
    frame_ticks: tuple[int, ...] = ()
    blur_px: tuple[float, ...] = ()

    @property
    def total_time_s(self) -> float:
        """End of the last exposure (``nan`` on failure).

        Examples
        --------
        >>> import qcontrol as qc, eye_vision as ev
        >>> from eye_vision.panorama.planning import plan_scan
        >>> cam = ev.Camera(640, 480, 686.0)
        >>> round(plan_scan(qc.Plant.thesis(), [0, 4], cam, frame_period_s=0.04).total_time_s, 3)
        0.05
        """
        return self.timeline.exposures[-1].end if self.timeline is not None else math.nan


def _blur(plant: Plant, timeline: Timeline, window: Exposure, camera: Camera, axis: str) -> float:
    rows, cols = exposure_path(plant, timeline, window, camera, axis=axis).extent_px
    return max(rows, cols)


def plan_scan(
    plant: Plant,
    levels: Sequence[int],
    camera: Camera,
    *,
    frame_period_s: float = 1 / 30,
    exposure_s: float = 0.010,
    max_blur_px: float = 1.0,
    methods: Sequence[str] = ("msdsvs", "time_optimal", "step"),
    accept: Callable[[Timeline, Exposure], bool] | None = None,
    axis: str = "pan",
    max_wait_frames: int = 60,
) -> ScanPlan:
    """Shortest frame-clocked scan of ``levels`` whose frames meet the blur bound.

    Parameters
    ----------
    plant : Plant
        The model (the scan's linear model is the one its largest move picks, §3.2.2).
    levels : sequence of int
        Positions to visit, a frame at each.
    camera : Camera
        Converts motion to pixels.
    frame_period_s, exposure_s : float
        Frame clock and exposure (``exposure_s <= frame_period_s``).
    max_blur_px : float
        Largest content motion allowed during an exposure, pixels.
    methods : sequence of {"msdsvs", "time_optimal", "step"}
        Per-move choices (:data:`MOVE_METHODS`).
    accept : callable(timeline, exposure) -> bool, optional
        Extra test of a candidate frame (e.g. quality after deblurring).
    axis : {"pan", "tilt"}
        The mechanism's rotation.
    max_wait_frames : int
        Frames to wait at most after a move before giving up.

    Examples
    --------
    >>> import qcontrol as qc, eye_vision as ev
    >>> from eye_vision.panorama.planning import plan_scan
    >>> cam = ev.Camera.from_field_of_view(640, 480, horizontal_fov_deg=50.0)
    >>> plan = plan_scan(qc.Plant.thesis(), [0, 4, 8], cam, max_blur_px=1.0)
    >>> plan.success, plan.move_methods, plan.frame_ticks
    (True, ('time_optimal', 'time_optimal'), (0, 1, 2))
    >>> step_only = plan_scan(qc.Plant.thesis(), [0, 4, 8], cam, methods=["step"])
    >>> step_only.total_time_s > plan.total_time_s
    True
    """
    levels = tuple(int(v) for v in levels)
    if not 0 < exposure_s <= frame_period_s:
        raise ValueError(f"exposure_s={exposure_s!r} must be in (0, frame_period_s={frame_period_s!r}]")
    if not max_blur_px >= 0:
        raise ValueError(f"max_blur_px={max_blur_px!r} must be >= 0 pixels")
    unknown = [m for m in methods if m not in MOVE_METHODS]
    if unknown or not methods:
        raise ValueError(f"methods={list(methods)!r} must be a non-empty subset of {sorted(MOVE_METHODS)}")
    model = scan_plant(plant, ScanTask(levels, exposure_s, frame_period_s))
    timeline = Timeline.step(levels[0], levels[0], min_level=model.min_level, max_level=model.max_level,
                             plant=model)
    first = Exposure(0.0, exposure_s, "frame 0")
    windows, ticks, blurs, chosen = [first], [0], [_blur(model, timeline, first, camera, axis)], []
    if blurs[0] > max_blur_px or (accept is not None and not accept(timeline, first)):
        return ScanPlan(None, False, "frame 0 (at rest) fails the bound: nothing can be planned")
    for j, (start, target) in enumerate(zip(levels, levels[1:], strict=False)):
        move_start = ticks[-1] * frame_period_s + exposure_s
        best = None
        for name in methods:
            method, options = MOVE_METHODS[name]
            try:
                move = get_method(method)(model, SaccadeTask(start, target), **options)
            except ValueError:
                continue    # no such command for this move (e.g. a constraint): try the others
            move = move.shifted(move_start).replace(exposures=())
            candidate = timeline.then(move)
            earliest = max(ticks[-1] + 1, math.ceil((candidate.end_time - exposure_s) / frame_period_s - 1e-9))
            for k in range(earliest, earliest + max_wait_frames):
                window = Exposure(k * frame_period_s, k * frame_period_s + exposure_s, f"frame {j + 1}")
                blur = _blur(model, candidate, window, camera, axis)
                if blur <= max_blur_px and (accept is None or accept(candidate, window)):
                    key = (k, candidate.n_switches - timeline.n_switches)
                    if best is None or key < best[0]:
                        best = (key, name, candidate, window, blur)
                    break
        if best is None:
            return ScanPlan(None, False, f"move {j} ({start}->{target}): no frame within {max_wait_frames} "
                            f"frames meets {max_blur_px} px with {list(methods)}; allow more blur, a "
                            f"shorter exposure or more waiting", tuple(chosen), tuple(ticks), tuple(blurs))
        (k, _), name, timeline, window, blur = best
        chosen.append(name)
        ticks.append(k)
        windows.append(window)
        blurs.append(blur)
    timeline = timeline.replace(exposures=tuple(windows),
                                meta={"task": "scan plan", "methods": list(chosen)})
    total = windows[-1].end
    return ScanPlan(timeline, True, f"{len(levels)} frames in {total * 1e3:.1f} ms (last frame at "
                    f"tick {ticks[-1]}), blur <= {max(blurs):.2f} px",
                    tuple(chosen), tuple(ticks), tuple(blurs))
