"""Named metrics a scenario can report, and the default columns of each task kind.

Each entry wraps a function of :mod:`qcontrol.metrics` with a column header, a display
scale and the task kinds it applies to.  Values are stored in the header's unit.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from qcontrol import metrics
from qcontrol.plant import Plant
from qcontrol.simulate import Command
from qcontrol.synth.saccade.sensitivity import max_residual
from qcontrol.timeline import Timeline

__all__ = ["DEFAULT_METRICS", "METRICS", "Evaluation", "MetricSettings", "MetricSpec"]


@dataclass(frozen=True)
class MetricSettings:
    """How results are measured (the ``metrics`` block of a scenario).

    Examples
    --------
    >>> from qcontrol.scenario import parse_scenario
    >>> s = parse_scenario("{version: 1, plant: {preset: thesis}, task: {kind: saccade,"
    ...                    " target_level: 4}, methods: [step], metrics: {band: 0.05}}")
    >>> s.metrics.band, s.metrics.sample_period_s, s.metrics.include
    (0.05, 0.0001, None)
    """

    band: float = 0.02
    sample_period_s: float = 1e-4
    horizon_s: float | None = None
    still_threshold_deg: float = 0.05
    include: tuple[str, ...] | None = None


@dataclass(frozen=True)
class Evaluation:
    """What a metric sees: the evaluation plant, the command, the task and the settings.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.scenario.catalogue import METRICS, Evaluation, MetricSettings
    >>> from qcontrol.synth.base import SaccadeTask
    >>> ev = Evaluation(qc.Plant.thesis(), qc.Timeline.step(0, 4), SaccadeTask(0, 4), MetricSettings())
    >>> round(METRICS["overshoot_pct"].compute(ev), 2)   # 100 e^{-ζπ/√(1-ζ²)} for a step
    54.45
    """

    plant: Plant
    command: Command
    task: object
    settings: MetricSettings
    limit_deg: float | None = None  # the case's pursuit limit (qcontrol.synth.bounds), if computed

    @property
    def start_angle(self) -> float:
        return float(self.plant.angle_of_level(self.command.initial_level))


@dataclass(frozen=True)
class MetricSpec:
    """A reportable metric: ``compute(evaluation)`` returns the value in ``header``'s unit."""

    name: str
    header: str
    kinds: frozenset[str]
    compute: Callable[[Evaluation], float]
    digits: int = 2
    scientific: bool = False
    count: bool = False  # a whole number (switches, a frame index): stored as an int in JSON

    def format(self, value: float) -> str:
        """Display text of ``value`` (``n/a`` for NaN or ``None``).

        Examples
        --------
        >>> import math
        >>> from qcontrol.scenario.catalogue import METRICS
        >>> METRICS["settling_time_ms"].format(220.25064), METRICS["n_switches"].format(4.0)
        ('220.25', '4')
        >>> METRICS["residual_vibration"].format(4.0742), METRICS["overshoot_pct"].format(math.nan)
        ('4.07e+00', 'n/a')
        """
        if value is None or (isinstance(value, float) and math.isnan(value)):
            return "n/a"
        if self.scientific:
            return f"{value:.2e}"
        if float(value).is_integer() and self.digits == 0:
            return str(int(value))
        return f"{value:.{self.digits}f}"


def _needs_timeline(function: Callable[[Timeline], float]) -> Callable[[Evaluation], float]:
    def compute(ev: Evaluation) -> float:
        if not isinstance(ev.command, Timeline):
            return math.nan  # a continuous reference command has no units to count
        return float(function(ev.command))

    return compute


def _settling(ev: Evaluation) -> float:
    move = abs(float(np.sum(ev.command.deltas)))
    band_deg = None if move > 0 else ev.settings.band * ev.plant.degrees_per_level
    return 1e3 * metrics.settling_time(
        ev.plant, ev.command, ev.settings.band, band_deg=band_deg, reference_time=0.0
    )


def _reference(ev: Evaluation):
    profile = ev.task.profile
    return lambda t: ev.start_angle + profile(t)


def _window(ev: Evaluation) -> tuple[float, float]:
    window = ev.task.window
    return (window.start, window.end)


def _exposure_motions(ev: Evaluation) -> list[float]:
    return [metrics.exposure_motion(ev.plant, ev.command, e) for e in _exposures(ev)]


def _exposures(ev: Evaluation):
    own = getattr(ev.command, "exposures", ())
    return own if own else getattr(ev.task, "exposures", ())


def _first_still_frame(ev: Evaluation) -> float:
    motions = _exposure_motions(ev)
    if not motions:
        return math.nan
    still = [m <= ev.settings.still_threshold_deg for m in motions]
    for j in range(len(still)):
        if all(still[j:]):
            return float(j + 1)
    return math.nan


def _max_motion(ev: Evaluation) -> float:
    motions = _exposure_motions(ev)
    return max(motions) if motions else math.nan


def _total_time(ev: Evaluation) -> float:
    exposures = _exposures(ev)
    end = max((e.end for e in exposures), default=0.0)
    return 1e3 * max(end, float(np.max(ev.command.times)) if len(ev.command.times) else 0.0)


def _window_switches(ev: Evaluation) -> float:
    """Unit toggles inside the pursuit's exposure window ``[start, end)`` (the tracking part)."""
    window = ev.task.window
    times = np.asarray(ev.command.times, dtype=float)
    inside = (times >= window.start) & (times < window.end)  # [start, end) like Exposure
    return float(np.abs(np.asarray(ev.command.deltas)[inside]).sum())


def _robust_residual(ev: Evaluation) -> float:
    """Largest residual vibration (% of the move) over ±10 % natural-frequency error."""
    return 100.0 * max_residual(ev.plant, ev.command, band=0.1)


def _max_unit_rate(timeline, policy: str = "fixed") -> float:
    """Under the export's allocation ``policy`` (``fixed``: the export's default; ``fifo``:
    the wear-levelling one a pursuit with ``min_on_time_s`` is designed for), labelled in
    the header; n/a (NaN) when no unit switches twice (0 Hz would read as a measurement)."""
    rate = metrics.max_unit_switching_rate(timeline, policy)
    return rate if rate > 0 else math.nan


def _rms(ev: Evaluation) -> float:
    return metrics.rms_error(ev.plant, ev.command, _reference(ev), _window(ev),
                             sample_period=ev.settings.sample_period_s)


def _rms_over_limit(ev: Evaluation) -> float:
    """The RMS error as a multiple of the case's pursuit limit (n/a without one)."""
    if ev.limit_deg is None or not ev.limit_deg > 0:
        return math.nan
    return _rms(ev) / ev.limit_deg


def _solve_per_sample(ev: Evaluation) -> float:
    """Median solver time per controller sample (ms) a method measured and recorded in its
    timeline's ``meta["solve_time_s"]`` (the MPC peer); n/a for the others."""
    timing = getattr(ev.command, "meta", {}).get("solve_time_s")
    return 1e3 * float(timing["median"]) if timing else math.nan


def _last_switch(ev: Evaluation) -> float:
    times = np.asarray(ev.command.times, dtype=float)
    return 1e3 * float(times[-1]) if times.size else 0.0


_SACCADE = frozenset({"saccade"})
_ALL = frozenset({"saccade", "pursuit", "scan"})
_SPECS = (
    MetricSpec("n_switches", "switches", _ALL,
               _needs_timeline(lambda tl: tl.n_switches), digits=0, count=True),
    MetricSpec("last_switch_ms", "last switch [ms]", _ALL, _last_switch),
    MetricSpec("window_switches", "switches in window", frozenset({"pursuit"}),
               _window_switches, digits=0, count=True),
    MetricSpec("settling_time_ms", "settling [ms]", _ALL, _settling),
    MetricSpec("overshoot_pct", "overshoot [%]", _SACCADE,
               lambda ev: 100.0 * metrics.overshoot(ev.plant, ev.command)),
    MetricSpec("rise_time_ms", "rise 10-90 % [ms]", _SACCADE,
               lambda ev: 1e3 * metrics.rise_time(ev.plant, ev.command)),
    MetricSpec("peak_velocity_deg_s", "peak velocity [deg/s]", _ALL,
               lambda ev: metrics.peak_velocity(ev.plant, ev.command), digits=1),
    MetricSpec("residual_vibration", "residual [levels]", _ALL,
               lambda ev: metrics.residual_vibration(ev.plant, ev.command), scientific=True),
    MetricSpec("max_unit_rate_hz", "max unit rate, fixed [Hz]", _ALL,
               _needs_timeline(_max_unit_rate), digits=1),
    MetricSpec("max_unit_rate_fifo_hz", "max unit rate, fifo [Hz]", _ALL,
               _needs_timeline(lambda tl: _max_unit_rate(tl, "fifo")), digits=1),
    MetricSpec("rms_error_deg", "RMS error [deg]", frozenset({"pursuit"}), _rms, digits=4),
    MetricSpec("rms_over_limit", "RMS / limit", frozenset({"pursuit"}), _rms_over_limit),
    MetricSpec("solve_ms_per_sample", "solve [ms/sample]", frozenset({"pursuit"}),
               _solve_per_sample, digits=3),
    MetricSpec("max_error_deg", "max error [deg]", frozenset({"pursuit"}),
               lambda ev: metrics.max_error(ev.plant, ev.command, _reference(ev), _window(ev),
                                            sample_period=ev.settings.sample_period_s),
               digits=4),
    MetricSpec("first_still_frame", "first still frame", frozenset({"saccade", "scan"}),
               _first_still_frame, digits=0, count=True),
    MetricSpec("max_exposure_motion_deg", "max motion in exposure [deg]",
               frozenset({"saccade", "scan"}), _max_motion, digits=4),
    MetricSpec("total_time_ms", "total time [ms]", frozenset({"scan"}), _total_time, digits=1),
    MetricSpec("robust_residual_pct", "max residual +-10 % fn [% of move]", _SACCADE,
               _robust_residual,
               digits=2),
)

METRICS = MappingProxyType({spec.name: spec for spec in _SPECS})

DEFAULT_METRICS = MappingProxyType({
    "saccade": ("n_switches", "last_switch_ms", "settling_time_ms", "overshoot_pct",
                "peak_velocity_deg_s", "residual_vibration"),
    "pursuit": ("rms_error_deg", "max_error_deg", "n_switches", "window_switches",
                "max_unit_rate_hz", "max_unit_rate_fifo_hz", "settling_time_ms",
                "residual_vibration"),
    "scan": ("total_time_ms", "n_switches", "max_exposure_motion_deg", "first_still_frame",
             "residual_vibration"),
})
