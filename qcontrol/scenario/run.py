"""Run a scenario: design every (case, method) pair, evaluate it, collect the results.

Plant choice is explicit: a saccade designs on ``plant.for_move(start, target)`` (the
amplitude-dependent frequency rule of §3.2.2) and is evaluated on the same rule applied
to the evaluation plant (``evaluation_plant`` if the scenario gives one, otherwise the
design plant).  Both plants are stored in every :class:`CaseResult`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from qcontrol.plant import Plant
from qcontrol.scenario.catalogue import DEFAULT_METRICS, METRICS, Evaluation
from qcontrol.scenario.schema import MethodChoice, Scenario
from qcontrol.simulate import Command
from qcontrol.synth import Task
from qcontrol.synth.scan import compose_scan, scan_plant
from qcontrol.timeline import Timeline

__all__ = ["CaseLimit", "CaseResult", "ScenarioResult", "run_scenario"]

#: the metric whose presence makes a pursuit scenario compute each case's limit
LIMIT_METRIC = "rms_over_limit"
#: label of the limit's row in the tables
LIMIT_LABEL = "limit: any command in the level bounds"


@dataclass(frozen=True)
class CaseLimit:
    """A case's pursuit limit (:func:`qcontrol.synth.bounds.pursuit_limit`), or why it failed.

    Examples
    --------
    >>> from qcontrol.scenario.run import CaseLimit
    >>> CaseLimit("ramp 500 ms", None, error="no optimum").success
    False
    """

    case: str
    limit: Any
    error: str | None = None

    @property
    def success(self) -> bool:
        return self.error is None


@dataclass(frozen=True)
class CaseResult:
    """One method on one case: its command, the plants used and the measured metrics.

    ``error`` holds the method's message when it could not design this case (e.g. an
    infeasible request); ``command`` is then ``None`` and ``metrics`` empty.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.scenario import parse_scenario
    >>> s = parse_scenario("{version: 1, plant: {preset: thesis}, task: {kind: saccade,"
    ...                    " target_level: 16}, methods: [msdsvs]}")
    >>> case = qc.run_scenario(s).results[0]
    >>> case.case, case.method, case.success, case.design_plant.natural_frequency_hz  # §3.2.2 rule
    ('0->16', 'msdsvs', True, 16.1)
    """

    case: str
    method: str
    method_name: str
    task: Task
    design_plant: Plant
    evaluation_plant: Plant
    command: Command | None
    implementable: bool
    metrics: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))
    notes: tuple[str, ...] = ()
    error: str | None = None
    design_seconds: float = 0.0

    @property
    def success(self) -> bool:
        return self.error is None


@dataclass(frozen=True)
class ScenarioResult:
    """All results of a scenario, with table and JSON views.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.scenario import parse_scenario
    >>> s = parse_scenario('''
    ... version: 1
    ... plant: {preset: thesis}
    ... task: {kind: saccade, target_level: 4}
    ... methods: [step]
    ... ''')
    >>> res = qc.run_scenario(s)
    >>> round(res.get("0->4", "step").metrics["settling_time_ms"], 1)
    220.3
    """

    scenario: Scenario
    results: tuple[CaseResult, ...]
    metric_names: tuple[str, ...]
    limits: tuple[CaseLimit, ...] = ()

    def get(self, case: str, method: str) -> CaseResult:
        """The result of ``method`` (label) on ``case`` (label).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.scenario import parse_scenario
        >>> res = qc.run_scenario(parse_scenario(
        ...     "{version: 1, plant: {preset: thesis}, task: {kind: saccade, target_level: 4},"
        ...     " methods: [step, msdsvs]}"))
        >>> res.get("0->4", "msdsvs").command.deltas.tolist()
        [2, 1, 1]
        >>> res.get("0->4", "zv")
        Traceback (most recent call last):
        ...
        KeyError: "no result for case '0->4' and method 'zv'"
        """
        for result in self.results:
            if result.case == case and result.method == method:
                return result
        raise KeyError(f"no result for case {case!r} and method {method!r}")

    @property
    def success(self) -> bool:
        return all(result.success for result in self.results)

    def rows(self) -> list[list[str]]:
        """Header row then one row per (case, method), values formatted for display.

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.scenario import parse_scenario
        >>> res = qc.run_scenario(parse_scenario(
        ...     "{version: 1, plant: {preset: thesis}, task: {kind: saccade, target_level: 4},"
        ...     " methods: [step], metrics: {include: [n_switches, overshoot_pct]}}"))
        >>> res.rows()
        [['case', 'method', 'switches', 'overshoot [%]'], ['0->4', 'step', '4', '54.45']]
        """
        header = ["case", "method"] + [METRICS[name].header for name in self.metric_names]
        rows = [header]
        failed = 0
        limits = {entry.case: entry for entry in self.limits}
        last = {result.case: k for k, result in enumerate(self.results)}
        for k, result in enumerate(self.results):
            if last[result.case] == k and result.case in limits:  # after the case's methods
                rows_after = [self._limit_row(limits[result.case])]
            else:
                rows_after = []
            method = result.method + ("" if result.implementable else " (not implementable)")
            if result.error is not None:
                failed += 1  # the text goes under the table (:meth:`failures`), not in a cell
                rows.append([result.case, method, f"failed [{failed}]"]
                            + [""] * (len(self.metric_names) - 1))
            else:
                rows.append([result.case, method] + [
                    METRICS[name].format(result.metrics.get(name, math.nan))
                    for name in self.metric_names
                ])
            rows += rows_after
        return rows

    def _limit_row(self, entry: CaseLimit) -> list[str]:
        """The limit's row: its value under the RMS column, 1.00 under ``RMS / limit``."""
        cells = []
        for name in self.metric_names:
            if entry.limit is None:
                cells.append("failed" if name == LIMIT_METRIC else "")
            elif name == "rms_error_deg":  # 3 significant digits: limits go down to 1e-5 deg
                cells.append(f"{entry.limit.rms_deg:.3g}")
            elif name == LIMIT_METRIC:
                cells.append(METRICS[name].format(1.0))
            else:
                cells.append("")
        return [entry.case, LIMIT_LABEL] + cells

    @property
    def all_failed(self) -> bool:
        """True if no (case, method) could be designed (the CLI then exits non-zero)."""
        return bool(self.results) and not any(result.success for result in self.results)

    def failures(self) -> list[str]:
        """One line per failed (case, method), numbered as the table's ``failed [k]`` cells.

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.scenario import parse_scenario
        >>> res = qc.run_scenario(parse_scenario(
        ...     "{version: 1, plant: {preset: thesis}, task: {kind: saccade, target_level: 4},"
        ...     " methods: [step, {name: msdsvs, max_switches: 4, min_interval_s: 0.05}],"
        ...     " metrics: {include: [n_switches]}}"))
        >>> print(res.to_text())  # doctest: +ELLIPSIS
        case  method    switches
        ----  ------  ----------
        0->4  step             4
        0->4  msdsvs  failed [1]
        <BLANKLINE>
        failed:
        [1] 0->4 / msdsvs: no zero-vibration command with at most 4 switches ends within ...
        """
        failed = [r for r in self.results if r.error is not None]
        lines = [f"[{k}] {r.case} / {r.method}: {r.error}" for k, r in enumerate(failed, 1)]
        return lines + [f"{e.case} / limit: {e.error}" for e in self.limits if e.error is not None]

    def to_markdown(self) -> str:
        """GitHub-flavoured markdown table of :meth:`rows`.

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.scenario import parse_scenario
        >>> res = qc.run_scenario(parse_scenario(
        ...     "{version: 1, plant: {preset: thesis}, task: {kind: saccade, target_level: 4},"
        ...     " methods: [step, msdsvs], metrics: {include: [settling_time_ms]}}"))
        >>> print(res.to_markdown())
        | case | method | settling [ms] |
        |---|---|---|
        | 0->4 | step | 220.25 |
        | 0->4 | msdsvs | 39.02 |
        """
        rows = self.rows()
        lines = ["| " + " | ".join(rows[0]) + " |", "|" + "---|" * len(rows[0])]
        lines += ["| " + " | ".join(row) + " |" for row in rows[1:]]
        failures = self.failures()
        if failures:
            lines += ["", "Failed:", ""] + [f"- {line}" for line in failures]
        return "\n".join(lines)

    def to_text(self) -> str:
        """Aligned plain-text table (what ``qcontrol compare`` prints).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.scenario import parse_scenario
        >>> res = qc.run_scenario(parse_scenario(
        ...     "{version: 1, plant: {preset: thesis}, task: {kind: saccade, target_level: [1, 4]},"
        ...     " methods: [msdsvs], metrics: {include: [n_switches, overshoot_pct]}}"))
        >>> print(res.to_text())
        case  method  switches  overshoot [%]
        ----  ------  --------  -------------
        0->1  msdsvs         3           0.00
        0->4  msdsvs         4           0.00
        """
        rows = self.rows()
        widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
        text = []
        for k, row in enumerate(rows):
            cells = [cell.ljust(w) if i < 2 else cell.rjust(w)
                     for i, (cell, w) in enumerate(zip(row, widths, strict=True))]
            text.append("  ".join(cells).rstrip())
            if k == 0:
                text.append("  ".join("-" * w for w in widths))
        failures = self.failures()
        if failures:
            text += ["", "failed:"] + failures
        return "\n".join(text)

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable summary (metrics in the header units, NaN as null).

        Examples
        --------
        >>> import json, qcontrol as qc
        >>> from qcontrol.scenario import parse_scenario
        >>> res = qc.run_scenario(parse_scenario(
        ...     "{version: 1, plant: {preset: thesis}, task: {kind: saccade, target_level: 4},"
        ...     " methods: [step], metrics: {include: [n_switches]}}"))
        >>> d = json.loads(json.dumps(res.to_dict()))       # plain JSON data
        >>> d["kind"], d["metric_units"], d["results"][0]["metrics"]  # counts are integers
        ('saccade', {'n_switches': 'switches'}, {'n_switches': 4})
        """
        def clean(name: str, value: float):
            if isinstance(value, float) and math.isnan(value):
                return None
            return int(value) if METRICS[name].count and float(value).is_integer() else value

        return {
            "scenario": self.scenario.name,
            "source": self.scenario.source,
            "kind": self.scenario.kind,
            "metric_units": {name: METRICS[name].header for name in self.metric_names},
            "results": [
                {
                    "case": r.case,
                    "method": r.method,
                    "method_name": r.method_name,
                    "implementable": r.implementable,
                    "design_plant": r.design_plant.to_dict(),
                    "evaluation_plant": r.evaluation_plant.to_dict(),
                    "metrics": {k: clean(k, v) for k, v in r.metrics.items()},
                    "notes": list(r.notes),
                    "error": r.error,
                    "design_seconds": r.design_seconds,
                }
                for r in self.results
            ],
            "limits": [
                {"case": e.case, "error": e.error} if e.limit is None else {
                    "case": e.case, "rms_deg": e.limit.rms_deg,
                    "relaxed_rms_deg": e.limit.relaxed_rms_deg,
                    "max_remainder_level": e.limit.max_remainder_level,
                    "bounds": list(e.limit.bounds), "grid_s": e.limit.grid_s,
                    "models": list(e.limit.models), "status": e.limit.status, "error": None}
                for e in self.limits
            ],
        }


def _metric_names(scenario: Scenario) -> tuple[str, ...]:
    if scenario.metrics.include is not None:
        return scenario.metrics.include
    names = DEFAULT_METRICS[scenario.kind]
    has_frames = any(getattr(task, "exposures", ()) for _, task in scenario.cases)
    if scenario.kind == "saccade" and has_frames:
        names = names + ("first_still_frame", "max_exposure_motion_deg")
    return names


def _plants(scenario: Scenario, task: Task) -> tuple[Plant, Plant]:
    evaluation = scenario.evaluation_plant or scenario.plant
    if task.kind == "saccade":
        return (scenario.plant.for_move(task.start_level, task.target_level),
                evaluation.for_move(task.start_level, task.target_level))
    if task.kind == "scan":
        return scan_plant(scenario.plant, task), scan_plant(evaluation, task)
    return scenario.plant, evaluation


def _design(choice: MethodChoice, plant: Plant, task: Task, evaluation_plant: Plant) -> Command:
    if task.kind == "scan" and "scan" not in choice.method.tasks:
        return compose_scan(choice.method, plant, task, choice.options)
    if choice.method.evaluation_aware:  # e.g. settle_optimal: instants tuned on the evaluation plant
        return choice.method.design(plant, task, choice.options, evaluation_plant=evaluation_plant)
    return choice.method.design(plant, task, choice.options)


def case_limit(scenario: Scenario, label: str, task: Task) -> CaseLimit:
    """The pursuit limit of one case on its evaluation plant, at the metric's sample period.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.scenario import parse_scenario
    >>> from qcontrol.scenario.run import case_limit
    >>> s = parse_scenario("{version: 1, plant: {preset: thesis}, task: {kind: pursuit,"
    ...     " duration_s: 0.05, profile: {shape: ramp, amplitude: 0.2}}, methods: [pwm_lqr]}")
    >>> entry = case_limit(s, *s.cases[0])
    >>> entry.success, entry.limit.bounds
    (True, (0, 1))
    """
    from qcontrol.synth.bounds import pursuit_limit

    _, evaluation_plant = _plants(scenario, task)
    try:
        limit = pursuit_limit(evaluation_plant, task, sample_period=scenario.metrics.sample_period_s)
    except ValueError as error:
        return CaseLimit(label, None, error=str(error))
    return CaseLimit(label, limit)


def run_case(scenario: Scenario, label: str, task: Task, choice: MethodChoice,
             names: tuple[str, ...], limit_deg: float | None = None) -> CaseResult:
    """Design and evaluate one method on one case."""
    common = dict(case=label, method=choice.label, method_name=choice.method.name, task=task,
                  implementable=choice.method.implementable)
    try:
        design_plant, evaluation_plant = _plants(scenario, task)
    except ValueError as error:  # a scan whose moves need different linear models
        return CaseResult(command=None, error=str(error), design_plant=scenario.plant,
                          evaluation_plant=scenario.evaluation_plant or scenario.plant,
                          **common)
    common.update(design_plant=design_plant, evaluation_plant=evaluation_plant)
    started = time.perf_counter()
    try:
        # a composed scan sees the scenario's plant with its amplitude rule, so that
        # compose_scan's one-model check compares the moves, not the chosen model with itself
        command = _design(choice, scenario.plant if task.kind == "scan" else design_plant,
                          task, evaluation_plant)
    except ValueError as error:
        return CaseResult(command=None, error=str(error), **common)
    elapsed = time.perf_counter() - started
    evaluation = Evaluation(evaluation_plant, command, task, scenario.metrics, limit_deg)
    values: dict[str, float] = {}
    notes: list[str] = []
    for name in names:
        spec = METRICS[name]
        if task.kind not in spec.kinds:
            values[name] = math.nan
            continue
        try:
            values[name] = float(spec.compute(evaluation))
        except ValueError as error:
            values[name] = math.nan
            notes.append(f"{name}: {error}")
    if isinstance(command, Timeline) and evaluation_plant != design_plant:
        tuned = "; optimised and" if choice.method.evaluation_aware else ";"
        notes.append(f"designed on {design_plant.describe()}{tuned} evaluated on "
                     f"{evaluation_plant.describe()}")
    return CaseResult(command=command, metrics=MappingProxyType(values), notes=tuple(notes),
                      design_seconds=elapsed, **common)


def run_scenario(
    scenario: Scenario, *, progress: Callable[[str], None] | None = None
) -> ScenarioResult:
    """Design every method on every case of ``scenario`` and measure the results.

    Parameters
    ----------
    scenario : Scenario
        From :func:`qcontrol.load_scenario`.
    progress : callable, optional
        Called with a short message after each (case, method) — the CLI prints them.

    Returns
    -------
    ScenarioResult

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.scenario import parse_scenario
    >>> s = parse_scenario("{version: 1, plant: {preset: thesis},"
    ...                    " task: {kind: saccade, target_level: [1, 2]}, methods: [step]}")
    >>> [r.metrics["n_switches"] for r in qc.run_scenario(s).results]
    [1.0, 2.0]
    """
    if not isinstance(scenario, Scenario):
        hint = " (a path: load it first with qc.load_scenario(path))" if isinstance(
            scenario, (str, bytes)) or hasattr(scenario, "__fspath__") else ""
        raise TypeError(f"scenario={scenario!r:.60} must be a Scenario from qc.load_scenario or "
                        f"parse_scenario; got {type(scenario).__name__}{hint}")
    if progress is not None and not callable(progress):
        raise TypeError(f"progress={progress!r:.60} must be a callable taking a message, or None")
    names = _metric_names(scenario)
    results = []
    limits = []
    total = len(scenario.cases) * len(scenario.methods)
    for label, task in scenario.cases:
        limit_deg = None
        if scenario.kind == "pursuit" and LIMIT_METRIC in names:
            entry = case_limit(scenario, label, task)
            limits.append(entry)
            limit_deg = entry.limit.rms_deg if entry.success else None
            if progress is not None:
                status = "ok" if entry.success else f"failed: {entry.error}"
                progress(f"{label} / limit: {status}")
        for choice in scenario.methods:
            result = run_case(scenario, label, task, choice, names, limit_deg)
            results.append(result)
            if progress is not None:
                status = "ok" if result.success else f"failed: {result.error}"
                progress(f"[{len(results)}/{total}] {label} / {choice.label}: {status}")
    return ScenarioResult(scenario, tuple(results), names, tuple(limits))
