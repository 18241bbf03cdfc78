"""YAML scenario schema (version 1) and its validating loader.

A scenario describes one task (a saccade, a pursuit or a scan, possibly several cases of
it), the plant, which methods to compare and how to measure them.  Unknown keys are
errors; every error names the file, the key path and what is allowed.

Schema
------
.. code-block:: yaml

    version: 1                       # required; the schema's major version
    name: step_fig9                  # optional (default: file stem)
    description: free text           # optional
    plant:                           # required: design plant (see Plant.from_dict)
      preset: thesis                 #   thesis | thesis_pair | thesis_third_order, or fields:
      order: 2                       #   2 (eq 5) or 3 (eq 40)
      natural_frequency_hz: 14.4
      damping_ratio: 0.19
      degrees_per_level: 0.6407      #   or residue: 6650.3 (K of eq 5)
      time_constant_s: 0.005         #   order 3 only
      min_level: 0                   #   -16 for the antagonistic pair
      max_level: 16
      large_stroke_frequency_hz: 16.1
    evaluation_plant: {...}          # optional: evaluate on another (mismatched) plant
    task:
      kind: saccade                  # saccade | pursuit | scan
      # saccade:
      start_level: 0
      target_level: 4                # an int, a list, or {from: 1, to: 16}
      frames: {rate_hz: 30, exposure_s: 0.01, count: 8, start_s: 0.0}   # optional
      # pursuit:
      duration_s: 0.36
      start_level: 0
      target_level: 1
      profile: {shape: half_triangle, amplitude: 1, units: levels}
      exposure: {start: 0.0, end: 0.36}   # optional, default the whole duration
      pulses: 20                     # optional test condition for pulse-based methods
      # scan:
      levels: [0, 4, 8, 12, 16]
      exposure_s: 0.033
      move_time_s: 0.06
      cases:                         # optional: each item overrides task fields
        - {label: test 1, duration_s: 0.5, profile: {shape: ramp}}
    methods:                         # required: names or {name:, label:, <options>}
      - step
      - {name: msdsvs, label: MSDSVS bounded, objective: min_switches}
    metrics:                         # optional
      band: 0.02                     # settling band, fraction of the move
      sample_period_s: 1.0e-4        # RMS error sampling
      horizon_s: 0.4                 # plot horizon (default: automatic)
      still_threshold_deg: 0.05      # frame counts as still below this motion
      include: [settling_time_ms, n_switches]   # optional subset / order of columns
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import yaml

from qcontrol.metrics import MAX_SAMPLES
from qcontrol.plant import Plant
from qcontrol.scenario.catalogue import METRICS, MetricSettings
from qcontrol.scenario.names import clash
from qcontrol.synth import Method, PursuitTask, SaccadeTask, ScanTask, Task, get_method
from qcontrol.synth.base import (
    MAX_FRAME_RATE_HZ,
    MAX_FRAMES,
    MAX_PURSUIT_DURATION_S,
    MAX_SCAN_LEVELS,
)
from qcontrol.synth.pursuit.targets import check_within_increment, profile_from_spec
from qcontrol.timeline import MAX_TIME_S, Exposure

__all__ = [
    "MethodChoice",
    "MetricSettings",
    "Scenario",
    "ScenarioError",
    "load_plant",
    "load_scenario",
    "parse_scenario",
]

SCHEMA_VERSION = 1
_TOP_KEYS = ("version", "name", "description", "plant", "evaluation_plant", "task", "methods",
             "metrics")
_TASK_KEYS = {
    "saccade": ("start_level", "target_level", "frames"),
    "pursuit": ("duration_s", "start_level", "target_level", "profile", "exposure", "pulses"),
    "scan": ("levels", "exposure_s", "move_time_s"),
}
_REQUIRED_TASK_KEYS = {"saccade": ("target_level",), "pursuit": ("duration_s", "profile"),
                       "scan": _TASK_KEYS["scan"]}
_METRIC_KEYS = ("band", "sample_period_s", "horizon_s", "still_threshold_deg", "include")
MAX_CASES = 1_000  # task.cases: each case is designed by every method
MAX_TEXT_CHARS = 1_000_000  # a scenario or plant file (the shipped ones are < 3 kB); parsing
# YAML costs ~1 s per MB


class ScenarioError(ValueError):
    """A scenario file that does not follow the schema (message names file and key)."""


@dataclass(frozen=True)
class MethodChoice:
    """One method to run, with its validated options and a column label.

    Examples
    --------
    >>> from qcontrol.scenario import parse_scenario
    >>> s = parse_scenario("{version: 1, plant: {preset: thesis}, task: {kind: saccade, target_level: 4},"
    ...                    " methods: [{name: msdsvs, label: fastest, objective: min_time}]}")
    >>> (choice,) = s.methods
    >>> choice.label, choice.method.name, choice.options["objective"], choice.options["levels"]
    ('fastest', 'msdsvs', 'min_time', 'bounded')
    """

    method: Method
    options: Mapping[str, Any]
    label: str


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: plant, task cases, methods and metric settings.

    Examples
    --------
    >>> import qcontrol as qc
    >>> s = qc.scenario.parse_scenario('''
    ... version: 1
    ... plant: {preset: thesis}
    ... task: {kind: saccade, start_level: 0, target_level: [2, 4]}
    ... methods: [step]
    ... ''')
    >>> [label for label, _ in s.cases], s.methods[0].label
    (['0->2', '0->4'], 'step')
    """

    name: str
    plant: Plant
    kind: str
    cases: tuple[tuple[str, Task], ...]
    methods: tuple[MethodChoice, ...]
    metrics: MetricSettings = MetricSettings()
    evaluation_plant: Plant | None = None
    description: str = ""
    source: str = "<string>"
    raw: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}), repr=False)


# ---------------------------------------------------------------------- helpers
class _Path:
    """Builds error messages ``<file>: <key.path>: <problem>``."""

    def __init__(self, source: str) -> None:
        self.source = source

    def error(self, where: str, message: str) -> ScenarioError:
        return ScenarioError(f"{self.source}: {where}: {message}")

    def mapping(self, value: Any, where: str, allowed: tuple[str, ...]) -> Mapping[str, Any]:
        if not isinstance(value, Mapping):
            raise self.error(where, f"must be a mapping, got {type(value).__name__}")
        unknown = sorted(str(k) for k in value if k not in allowed)
        if unknown:
            raise self.error(
                where, f"unknown key(s) {', '.join(unknown)}; allowed: {', '.join(allowed)}"
            )
        return value

    def integer(self, value: Any, where: str) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(where, f"{value!r} must be an integer")
        return value

    def number(self, value: Any, where: str, *, positive: bool = True) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(where, f"{value!r} must be a number")
        value = float(value)
        if not math.isfinite(value) or (positive and value <= 0):
            raise self.error(where, f"{value!r} must be a {'positive ' if positive else ''}"
                                    "finite number")
        return value


class _Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):  # libyaml's parser when built
    """Safe YAML loader that also reads ``1e-4`` (no dot) as a float, as YAML 1.2 does."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def _check_size(text: str, source: Any) -> None:
    if len(text) > MAX_TEXT_CHARS:
        raise ScenarioError(f"{source}: {len(text):,} characters, over the limit of "
                            f"{MAX_TEXT_CHARS:,}; a long samples profile or list must be "
                            "resampled or split")


def _read_yaml(text: str) -> Any:
    return yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass


def read_text_file(path: Any, what: str) -> str:
    """The UTF-8 text of a user's file, or ``ScenarioError`` naming the file (unreadable,
    binary / not UTF-8); ``TypeError`` if ``path`` is not a path.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from qcontrol.scenario.schema import read_text_file
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "x.yaml"
    >>> _ = path.write_bytes(b"\\xa6\\x00binary")
    >>> read_text_file(path, "scenario")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    qcontrol.scenario.schema.ScenarioError: .../x.yaml: not a text scenario (byte 0xa6 at offset 0 is not UTF-8)
    """
    if not isinstance(path, (str, Path)) and not hasattr(path, "__fspath__"):
        raise TypeError(f"path={path!r:.60} must be a file path (str or os.PathLike); "
                        f"got {type(path).__name__}")
    path = Path(path)
    try:
        return path.read_text(encoding="utf-8")
    except OSError as error:
        raise ScenarioError(f"{path}: cannot read the {what} ({error.strerror})") from None
    except UnicodeDecodeError as error:
        byte = error.object[error.start:error.start + 1].hex()
        raise ScenarioError(f"{path}: not a text {what} (byte 0x{byte} at offset "
                            f"{error.start} is not UTF-8)") from None


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file.

    Raises
    ------
    ValueError
        (:class:`ScenarioError`) naming the file, the key path and what is allowed.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.scenario import shipped_scenarios
    >>> s = qc.load_scenario(shipped_scenarios()["step_fig9"])
    >>> s.kind, s.plant.natural_frequency_hz
    ('saccade', 14.4)
    """
    text = read_text_file(path, "scenario")
    path = Path(path)
    return parse_scenario(text, source=str(path), default_name=path.stem)


def load_plant(path: str | Path) -> Plant:
    """Read a plant file: YAML or JSON holding the fields of ``Plant.from_dict`` (or a
    mapping ``{plant: {...}}``, e.g. a scenario's block copied out).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from qcontrol.scenario import load_plant
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "plant.yaml"
    >>> _ = path.write_text("plant: {preset: thesis_third_order, damping_ratio: 0.2}")
    >>> load_plant(path).describe()
    'order 3, fn 11.4 Hz, zeta 0.2, 0.6407 deg/level, tau 5 ms, levels 0..16'
    """
    text = read_text_file(path, "plant file")
    path = Path(path)
    _check_size(text, path)
    try:
        data = _read_yaml(text)
    except yaml.YAMLError as error:
        raise ScenarioError(f"{path}: not valid YAML/JSON ({error})") from None
    if isinstance(data, Mapping) and set(data) == {"plant"}:
        data = data["plant"]
    return _plant(_Path(str(path)), data, "plant")


def parse_scenario(text: str, *, source: str = "<string>", default_name: str = "scenario"):
    """Validate scenario YAML text (see :func:`load_scenario`).

    Examples
    --------
    >>> from qcontrol.scenario import parse_scenario
    >>> parse_scenario("{version: 1, plant: {preset: thesis}, task: {kind: saccade, "
    ...                "target_level: 3, colour: red}, methods: [step]}", source="s.yaml")
    ... # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    qcontrol.scenario.schema.ScenarioError: s.yaml: task: unknown key(s) colour; allowed: kind, ...
    """
    check = _Path(source)
    _check_size(text, source)
    try:
        data = _read_yaml(text)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else "YAML"
        raise check.error(where, f"not valid YAML ({getattr(error, 'problem', error)})") from None
    data = check.mapping(data, "top level", _TOP_KEYS)
    for key in ("version", "plant", "task", "methods"):
        if key not in data:
            raise check.error(key, "is required")
    version = data["version"]
    if isinstance(version, bool) or version != SCHEMA_VERSION:  # `version: true` is not 1
        raise check.error("version", f"{version!r} is not supported; this reader reads version 1")
    name = data.get("name", default_name)
    if not isinstance(name, str) or not name:
        raise check.error("name", f"{name!r} must be a non-empty string")
    plant = _plant(check, data["plant"], "plant")
    evaluation = (
        _plant(check, data["evaluation_plant"], "evaluation_plant")
        if data.get("evaluation_plant") is not None
        else None
    )
    kind, cases = _cases(check, data["task"], plant)
    methods = _methods(check, data["methods"], kind)
    metrics = _metrics(check, {} if data.get("metrics") is None else data["metrics"], kind,
                       cases)
    description = data.get("description", "")
    if not isinstance(description, str):
        raise check.error("description", "must be a string")
    return Scenario(
        name=name,
        plant=plant,
        kind=kind,
        cases=cases,
        methods=methods,
        metrics=metrics,
        evaluation_plant=evaluation,
        description=description.strip(),
        source=source,
        raw=MappingProxyType(dict(data)),
    )


def _plant(check: _Path, value: Any, where: str) -> Plant:
    try:
        return Plant.from_dict(value, where=where)
    except ValueError as error:
        raise ScenarioError(f"{check.source}: {error}") from None


def _cases(check: _Path, value: Any, plant: Plant) -> tuple[str, tuple[tuple[str, Task], ...]]:
    if not isinstance(value, Mapping):
        raise check.error("task", "must be a mapping with a 'kind' key")
    kind = value.get("kind")
    if not isinstance(kind, str) or kind not in _TASK_KEYS:
        raise check.error("task.kind", f"{kind!r} is not one of {', '.join(_TASK_KEYS)}")
    allowed = ("kind", "cases") + _TASK_KEYS[kind]
    check.mapping(value, "task", allowed)
    base = {k: v for k, v in value.items() if k not in ("kind", "cases")}
    overrides = value.get("cases")
    if overrides is None:
        variants = [("", base, "task")]
    else:
        if not isinstance(overrides, list) or not overrides:
            raise check.error("task.cases", "must be a non-empty list of mappings")
        if len(overrides) > MAX_CASES:
            raise check.error("task.cases", f"lists {len(overrides):,} cases, over the limit of "
                                            f"{MAX_CASES:,}; split the scenario into several")
        variants = []
        for i, item in enumerate(overrides):
            where = f"task.cases[{i}]"
            item = check.mapping(item, where, ("label",) + _TASK_KEYS[kind])
            label = item.get("label", "")
            if not isinstance(label, str):
                raise check.error(f"{where}.label", "must be a string")
            variants.append((label, {**base, **{k: v for k, v in item.items() if k != "label"}},
                             where))
    builder = {"saccade": _saccades, "pursuit": _pursuit, "scan": _scan}[kind]
    if overrides is not None and all(key in base for key in _REQUIRED_TASK_KEYS[kind]):
        builder(check, base, "task", plant)  # a complete task block is valid on its own: its
        # fields are checked (and named) where they are written, even those every case overrides
    cases: list[tuple[str, Task]] = []
    for label, fields, where in variants:
        for task in builder(check, fields, where, plant):
            cases.append((label or task.label, task))
    labels = [label for label, _ in cases]
    duplicate = next((x for x in labels if labels.count(x) > 1), None)
    if duplicate is not None:
        raise check.error("task.cases", f"two cases are labelled {duplicate!r}; labels must differ")
    if (same := clash(labels)) is not None:  # output files are named by the slug
        raise check.error("task.cases", f"case labels {same[0]!r} and {same[1]!r} give the same "
                                        f"file name {same[2]!r}; make them differ")
    return kind, tuple(cases)


def _level(check: _Path, value: Any, where: str, plant: Plant) -> int:
    level = check.integer(value, where)
    if not plant.min_level <= level <= plant.max_level:
        raise check.error(
            where, f"level {level} is outside the plant's range [{plant.min_level}, "
                   f"{plant.max_level}]"
        )
    return level


def _saccades(check: _Path, fields: Mapping[str, Any], where: str, plant: Plant):
    start = _level(check, fields.get("start_level", 0), f"{where}.start_level", plant)
    if "target_level" not in fields:
        raise check.error(f"{where}.target_level", "is required for a saccade")
    raw = fields["target_level"]
    if isinstance(raw, Mapping):
        check.mapping(raw, f"{where}.target_level", ("from", "to"))
        lo = check.integer(raw.get("from"), f"{where}.target_level.from")
        hi = check.integer(raw.get("to"), f"{where}.target_level.to")
        step = 1 if hi >= lo else -1
        raw = list(range(lo, hi + step, step))
    if isinstance(raw, list) and not raw:
        raise check.error(f"{where}.target_level", "[] must list at least one target level")
    targets = raw if isinstance(raw, list) else [raw]
    exposures = _frames(check, fields.get("frames"), f"{where}.frames")
    tasks = []
    for i, target in enumerate(targets):
        path = f"{where}.target_level" + (f"[{i}]" if isinstance(raw, list) else "")
        target = _level(check, target, path, plant)
        if target == start:
            raise check.error(path, f"target {target} equals the start level; nothing to move")
        tasks.append(SaccadeTask(start, target, exposures))
    return tasks


def _frames(check: _Path, value: Any, where: str) -> tuple[Exposure, ...]:
    if value is None:
        return ()
    value = check.mapping(value, where, ("rate_hz", "exposure_s", "count", "start_s"))
    for key in ("rate_hz", "exposure_s", "count"):
        if key not in value:
            raise check.error(f"{where}.{key}", "is required")
    rate = check.number(value["rate_hz"], f"{where}.rate_hz")
    exposure = check.number(value["exposure_s"], f"{where}.exposure_s")
    count = check.integer(value["count"], f"{where}.count")
    if not 1 <= count <= MAX_FRAMES:
        raise check.error(f"{where}.count", f"{count} must be >= 1 and <= {MAX_FRAMES:,}")
    if rate > MAX_FRAME_RATE_HZ:
        raise check.error(f"{where}.rate_hz", f"{rate:g} Hz is over the limit of "
                                              f"{MAX_FRAME_RATE_HZ:g} Hz (the 10 us tick)")
    start = check.number(value.get("start_s", 0.0), f"{where}.start_s", positive=False)
    if exposure >= 1.0 / rate:
        raise check.error(f"{where}.exposure_s", f"{exposure} s does not fit in a frame period "
                                                 f"of {1 / rate:.6g} s ({where}.rate_hz={rate:g})")
    return tuple(Exposure(start + j / rate, start + j / rate + exposure, f"frame {j + 1}")
                 for j in range(count))


def _pursuit(check: _Path, fields: Mapping[str, Any], where: str, plant: Plant):
    for key in ("duration_s", "profile"):
        if key not in fields:
            raise check.error(f"{where}.{key}", "is required for a pursuit")
    duration = check.number(fields["duration_s"], f"{where}.duration_s")
    if not 0 < duration <= MAX_PURSUIT_DURATION_S:
        raise check.error(f"{where}.duration_s", f"duration={duration!r} must be a finite number of seconds "
                                                 f"> 0 and <= {MAX_PURSUIT_DURATION_S:g} (a pursuit's desired "
                                                 "motion)")
    start = _level(check, fields.get("start_level", 0), f"{where}.start_level", plant)
    target = _level(check, fields.get("target_level", start + 1), f"{where}.target_level", plant)
    try:
        # the rule of qc.pursuit: a level is this increment's step, the default size one
        # level toward target_level
        profile = profile_from_spec(plant, fields["profile"], duration=duration,
                                    start_level=start, target_level=target,
                                    where=f"{where}.profile")
    except ValueError as error:
        raise ScenarioError(f"{check.source}: {error}") from None
    exposure = None
    if fields.get("exposure") is not None:
        raw = check.mapping(fields["exposure"], f"{where}.exposure", ("start", "end"))
        try:
            exposure = Exposure(raw.get("start", 0.0), raw.get("end", duration))
        except ValueError as error:
            raise check.error(f"{where}.exposure", str(error)) from None
        if exposure.start < 0:
            raise check.error(f"{where}.exposure.start", f"{exposure.start} s must be >= 0 (the "
                                                         "tracking starts at 0)")
        if exposure.end > duration + 1e-12:
            raise check.error(f"{where}.exposure.end", f"{exposure.end} s must not exceed "
                                                       f"duration_s={duration}")
    pulses = fields.get("pulses")
    if pulses is not None:
        pulses = check.integer(pulses, f"{where}.pulses")
        if pulses < 1:
            raise check.error(f"{where}.pulses", f"{pulses!r} must be a positive integer")
    try:
        task = PursuitTask(profile, duration, start, target, exposure, pulses)
        check_within_increment(plant, task)  # one increment, the profile inside it (eq 47),
        # as every pursuit method requires: refused here, naming the file, not at design time
    except ValueError as error:
        raise check.error(where, str(error)) from None
    return [task]


def _scan(check: _Path, fields: Mapping[str, Any], where: str, plant: Plant):
    for key in _TASK_KEYS["scan"]:
        if key not in fields:
            raise check.error(f"{where}.{key}", "is required for a scan")
    levels = fields["levels"]
    if not isinstance(levels, list):
        raise check.error(f"{where}.levels", "must be a list of levels")
    if len(levels) > MAX_SCAN_LEVELS:
        raise check.error(f"{where}.levels", f"lists {len(levels):,} levels, over the limit of "
                                             f"{MAX_SCAN_LEVELS:,}; split the scan into several")
    levels = [_level(check, v, f"{where}.levels[{i}]", plant) for i, v in enumerate(levels)]
    try:
        return [ScanTask(tuple(levels), check.number(fields["exposure_s"], f"{where}.exposure_s"),
                         check.number(fields["move_time_s"], f"{where}.move_time_s"))]
    except ValueError as error:
        if isinstance(error, ScenarioError):
            raise
        raise check.error(where, str(error)) from None


def _methods(check: _Path, value: Any, kind: str) -> tuple[MethodChoice, ...]:
    if not isinstance(value, list) or not value:
        raise check.error("methods", "must be a non-empty list of method names or mappings")
    choices = []
    for i, item in enumerate(value):
        where = f"methods[{i}]"
        if isinstance(item, str):
            item = {"name": item}
        if not isinstance(item, Mapping) or "name" not in item:
            raise check.error(where, "must be a method name or a mapping with a 'name' key")
        try:
            method = get_method(item["name"])
        except ValueError as error:
            raise check.error(f"{where}.name", str(error)) from None
        serves = method.tasks | ({"scan"} if "saccade" in method.tasks else set())
        if kind not in serves:
            raise check.error(
                f"{where}.name",
                f"method {method.name!r} designs {', '.join(sorted(serves))} tasks, not {kind!r}",
            )
        label = item.get("label", method.name)
        if not isinstance(label, str) or not label:
            raise check.error(f"{where}.label", "must be a non-empty string")
        given = {k: v for k, v in item.items() if k not in ("name", "label")}
        try:
            options = method.resolve_options(given, where=where)
        except ValueError as error:
            raise ScenarioError(f"{check.source}: {error}") from None
        choices.append(MethodChoice(method, options, label))
    labels = [choice.label for choice in choices]
    duplicate = next((x for x in labels if labels.count(x) > 1), None)
    if duplicate is not None:
        raise check.error("methods", f"two methods are labelled {duplicate!r}; add distinct "
                                     "'label' keys")
    if (same := clash(labels)) is not None:  # output files are named by the slug
        raise check.error("methods", f"method labels {same[0]!r} and {same[1]!r} give the same "
                                     f"file name {same[2]!r}; add distinct 'label' keys")
    return tuple(choices)


def _metrics(check: _Path, value: Any, kind: str,
             cases: tuple[tuple[str, Task], ...]) -> MetricSettings:
    value = check.mapping(value, "metrics", _METRIC_KEYS)
    band = check.number(value.get("band", 0.02), "metrics.band")
    if band >= 1:
        raise check.error("metrics.band", f"{band} must be a fraction below 1 (0.02 is 2 %)")
    sample = check.number(value.get("sample_period_s", 1e-4), "metrics.sample_period_s")
    for label, task in cases:  # the tracking errors sample each pursuit's window
        if isinstance(task, PursuitTask):
            span = task.window.end - task.window.start
            if span / sample > MAX_SAMPLES:
                raise check.error("metrics.sample_period_s",
                                  f"{sample:g} s gives {span / sample:.3g} samples over the "
                                  f"{span:g} s window of case {label!r}, over the limit of "
                                  f"{MAX_SAMPLES:,}; raise it to at least "
                                  f"{span / MAX_SAMPLES:.3g} s")
    horizon = value.get("horizon_s")
    if horizon is not None:
        horizon = check.number(horizon, "metrics.horizon_s")
        if horizon > MAX_TIME_S:
            raise check.error("metrics.horizon_s", f"{horizon:g} s is beyond the limit of "
                                                   f"{MAX_TIME_S:g} s (a timeline's span)")
    still = check.number(value.get("still_threshold_deg", 0.05), "metrics.still_threshold_deg")
    include = value.get("include")
    if include is not None:
        if not isinstance(include, list) or not include:
            raise check.error("metrics.include", "must be a non-empty list of metric names")
        for i, name in enumerate(include):
            if name in include[:i]:
                raise check.error(f"metrics.include[{i}]",
                                  f"{name!r} is already listed (metrics.include[{include.index(name)}]); "
                                  "each column once")
            if not isinstance(name, str) or name not in METRICS:
                raise check.error(f"metrics.include[{i}]",
                                  f"{name!r} is not a metric; known: {', '.join(METRICS)}")
            if kind not in METRICS[name].kinds:  # it would be a column of n/a
                fitting = [m for m, spec in METRICS.items() if kind in spec.kinds]
                raise check.error(f"metrics.include[{i}]",
                                  f"{name!r} is not defined for a {kind} task; a {kind} has: "
                                  f"{', '.join(fitting)}")
        include = tuple(include)
    return MetricSettings(band, sample, horizon, still, include)
