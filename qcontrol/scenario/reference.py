"""The scenario reference, generated from the code: schema keys, metrics, methods.

Each table is built from what the toolbox itself accepts, so the documentation cannot
drift from the behaviour:

* **keys** — the keys :func:`~qcontrol.scenario.parse_scenario` accepts at every place of
  a scenario are *asked of the validator* (a probe key is refused with the list of allowed
  keys); each key's type, default, unit and meaning come from :data:`KEY_DOCS` here, the
  plant's fields from :class:`~qcontrol.plant.Plant` (its dataclass defaults and its
  numpydoc ``Parameters``).  A key the validator accepts without a description here, or a
  description of a key it no longer accepts, is an error: regenerating the docs fails.
* **metrics** — :data:`~qcontrol.scenario.METRICS` and
  :data:`~qcontrol.scenario.DEFAULT_METRICS`, with the meaning from :data:`METRIC_DOCS`.
* **methods** — the registry :data:`qcontrol.synth.METHODS` and each method's declared
  options (:meth:`qcontrol.synth.options.Options.declared`: name, type, default, bounds,
  description).

The generated markdown lives in ``docs/scenarios.md`` between ``<!-- generated: NAME -->``
and ``<!-- end generated -->`` markers; ``python -m qcontrol.cli.reference`` rewrites
them (``--check`` only compares) and ``tests/test_docs_reference.py`` fails when they
differ from what this module prints now.

Examples
--------
>>> from qcontrol.scenario.reference import scenario_keys, sections
>>> keys = {key.path: key for key in scenario_keys()}
>>> keys["task.target_level"].kinds, keys["metrics.band"].default
(('saccade', 'pursuit'), '0.02')
>>> sorted(sections())
['keys', 'methods', 'metrics']
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Mapping
from dataclasses import dataclass

from qcontrol.plant import Plant
from qcontrol.profiles import SHAPES
from qcontrol.scenario.catalogue import DEFAULT_METRICS, METRICS
from qcontrol.scenario.schema import ScenarioError, parse_scenario
from qcontrol.scenario.shipped import shipped_scenarios_dir
from qcontrol.synth import METHODS
from qcontrol.synth.options import Option

__all__ = ["KEY_DOCS", "METRIC_DOCS", "Key", "generated_sections", "keys_markdown",
           "methods_markdown", "metrics_markdown", "replace_section", "scenario_keys", "sections"]

KINDS = ("saccade", "pursuit", "scan")
_PROBE = "zz_probe_key"

#: how each schema key is documented: (type, default, meaning); the unit comes from the
#: name's suffix (``_s``, ``_hz``, ``_deg``) unless the meaning says otherwise
KEY_DOCS: Mapping[str, tuple[str, str, str]] = {
    "version": ("int", "required", "the schema's major version; must be `1`"),
    "name": ("str", "file stem", "the scenario's name (output folder, report titles)"),
    "description": ("str", "empty", "free text, shown in reports"),
    "plant": ("mapping", "required", "the design plant: a `preset` and/or the plant fields "
                                     "below (`Plant.from_dict`)"),
    "evaluation_plant": ("mapping", "the design plant", "evaluate on another (mismatched) "
                                                       "plant; same keys as `plant`"),
    "plant.preset": ("str", "none", "`thesis` (2nd order, 0..16), `thesis_pair` (2nd order, "
                                    "-16..16), `thesis_third_order`; other keys override it"),
    "plant.order": ("int", "2 (3 if `time_constant_s` is given)", "2 (eq 5) or 3 (eq 40)"),
    "plant.residue": ("float", "none", "`K` of eq 5 (deg/s² per level) instead of "
                                      "`degrees_per_level` (Ψ = K / ωn²)"),
    "task": ("mapping", "required", "what to do: `kind` and the kind's keys"),
    "task.kind": ("str", "required", "`saccade` (point-to-point), `pursuit` (track a profile) "
                                     "or `scan` (visit levels, one exposure each)"),
    "task.cases": ("list of mappings", "one case", "test conditions: each item overrides the "
                                                   "task's keys and may carry a `label`"),
    "task.cases[].label": ("str", "the task's label", "the case's row label (`0->4`, "
                                                      "`ramp 360 ms`, ... by default)"),
    "task.start_level": ("int", "0", "the level the command starts from"),
    "task.target_level": ("int, list or {from, to}", "saccade: required; pursuit: "
                          "`start_level` + 1",
                          "saccade: one target, a list (one case each) or a range "
                          "`{from: 1, to: 16}` (descending too: `{from: 16, to: 1}`); pursuit: "
                          "`start_level` ± 1 (one increment, eq 47)"),
    "task.target_level.from": ("int", "required", "first target of the range (inclusive)"),
    "task.target_level.to": ("int", "required", "last target of the range (inclusive; "
                                                "below `from` counts down)"),
    "task.frames": ("mapping", "none", "camera frames to evaluate after a saccade (adds "
                                       "`first_still_frame`, `max_exposure_motion_deg`)"),
    "task.frames.rate_hz": ("float", "required", "frame rate"),
    "task.frames.exposure_s": ("float", "required", "exposure of each frame (below one frame "
                                                    "period)"),
    "task.frames.count": ("int", "required", "number of frames (≥ 1)"),
    "task.frames.start_s": ("float", "0", "opening of the first frame"),
    "task.duration_s": ("float", "required", "length of the desired motion (≤ 60 s)"),
    "task.profile": ("mapping", "required", "the desired motion above the start level"),
    "task.profile.shape": ("str", "required", "one of " + ", ".join(f"`{s}`" for s in SHAPES)),
    "task.profile.amplitude": ("float", "one level toward `target_level`",
                               "peak (a ramp's final) displacement, signed, in `units`; not "
                               "for `constant_velocity` or `samples`"),
    "task.profile.velocity": ("float", "one level over `duration_s`", "`constant_velocity` "
                                                                      "only: signed speed in "
                                                                      "`units` per second"),
    "task.profile.units": ("str", "`levels` (`samples`: `degrees`)", "`levels` or `degrees`: "
                                                                     "units of `amplitude`, "
                                                                     "`velocity`, `values`"),
    "task.profile.times": ("list of float", "required for `samples`", "`samples` only: "
                           "strictly increasing times [s] from 0 to `duration_s`"),
    "task.profile.values": ("list of float", "required for `samples`", "`samples` only: the "
                            "motion at `times`, in `units`; linear in between"),
    "task.profile.accel_fraction": ("float", "1/3", "`trapezoid` and `s_curve` only: fraction "
                                    "of `duration_s` spent accelerating (and decelerating), in (0, 0.5]"),
    "task.profile.jerk_fraction": ("float", "0.25", "`s_curve` only: fraction of each "
                                   "acceleration phase over which the acceleration ramps, in (0, 0.5]"),
    "task.profile.expression": ("str", "required for `expression`", "`expression` only: a formula "
                                "in `t` (seconds) giving the motion in `units`, e.g. "
                                "`8*t - 2*sin(2*pi*t)`; parsed against a whitelist, never eval'd"),
    "task.exposure": ("mapping", "the whole duration", "window in which tracking is measured "
                                                       "(RMS error, switches in window)"),
    "task.exposure.start": ("float", "0", "window start [s], ≥ 0"),
    "task.exposure.end": ("float", "`duration_s`", "window end [s], ≤ `duration_s`"),
    "task.pulses": ("int", "none (the method's)", "the test condition's number of pulse "
                                                  "primitives (Table 13), used by pulse-based "
                                                  "methods unless their own `pulses` is set"),
    "task.levels": ("list of int", "required", "the levels to visit in turn (consecutive "
                                               "levels differ)"),
    "task.exposure_s": ("float", "required", "exposure at each level"),
    "task.move_time_s": ("float", "required", "time from one exposure's end to the next "
                                              "one's start"),
    "methods": ("list", "required", "method names, or mappings `{name:, label:, <options>}` "
                                    "(options: see the methods table)"),
    "methods[].name": ("str", "required", "a registered method (`qcontrol methods`)"),
    "methods[].label": ("str", "the name", "the column / file label (labels must differ)"),
    "metrics": ("mapping", "defaults", "how results are measured"),
    "metrics.band": ("float", "0.02", "settling band, a fraction of the move (below 1)"),
    "metrics.sample_period_s": ("float", "1e-4", "sampling of the RMS / max tracking error "
                                                "(midpoint rule)"),
    "metrics.horizon_s": ("float", "automatic", "plot horizon"),
    "metrics.still_threshold_deg": ("float", "0.05", "a frame is still below this motion "
                                                     "(peak to peak)"),
    "metrics.include": ("list of str", "the kind's defaults", "which metrics, in which order "
                                                              "(names of the metrics table)"),
}

#: the meaning of each metric of :data:`~qcontrol.scenario.METRICS`
METRIC_DOCS: Mapping[str, str] = {
    "n_switches": "unit toggles of the command (sum of |Δ level|)",
    "last_switch_ms": "time of the last switch",
    "window_switches": "unit toggles inside the exposure window `[start, end)`",
    "settling_time_ms": "last exit from the band `|θ − θ_f| ≤ band·|θ_f − θ₀|`, from t = 0",
    "overshoot_pct": "peak beyond the final angle, % of the move",
    "rise_time_ms": "10 % to 90 % of the move",
    "peak_velocity_deg_s": "largest |θ̇|",
    "residual_vibration": "envelope of the free vibration after the last switch (modal state)",
    "max_unit_rate_hz": "fastest switching of one PZT unit under fixed allocation (the "
                        "export's default); n/a when no unit switches twice",
    "max_unit_rate_fifo_hz": "the same under `fifo` (wear-levelling) allocation",
    "rms_error_deg": "`√(mean (θ − θ_d)²)` over the exposure window at `sample_period_s`",
    "max_error_deg": "largest |θ − θ_d| over the exposure window",
    "first_still_frame": "1-based index of the first frame from which every frame moves less "
                         "than `still_threshold_deg`",
    "max_exposure_motion_deg": "largest peak-to-peak motion within one exposure",
    "total_time_ms": "end of the last exposure (or switch) of a scan",
    "robust_residual_pct": "largest residual vibration over ±10 % natural-frequency error, "
                           "% of the move",
    "rms_over_limit": "`rms_error_deg` divided by the pursuit limit: the lowest RMS error any "
                      "command within the level bounds can reach (a certified lower bound, SOCP by "
                      "Clarabel through cvxpy); also adds a row for the limit itself",
    "solve_ms_per_sample": "median solver time per control sample of an online method (MPC); "
                           "n/a for offline designs",
}

_UNITS = (("_hz", "Hz"), ("_s", "s"), ("_deg", "deg"), ("_ms", "ms"), ("_pct", "%"))
#: units of keys whose name carries none
_UNIT_OF = {"task.exposure.start": "s", "task.exposure.end": "s", "task.profile.times": "s",
            "plant.degrees_per_level": "deg/level", "plant.residue": "deg/s² per level"}


def _cell(text: str) -> str:
    """Text safe in a markdown table cell (a ``|`` would end the cell, even in code)."""
    return text.replace("|", "\\|").replace("\n", " ")


@dataclass(frozen=True)
class Key:
    """One scenario key: dotted path (``[]`` for list items), task kinds, type, default,
    unit and meaning.

    Examples
    --------
    >>> from qcontrol.scenario.reference import Key
    >>> Key("metrics.band", (), "float", "0.02", "", "settling band").path
    'metrics.band'
    """

    path: str
    kinds: tuple[str, ...]
    type: str
    default: str
    unit: str
    description: str
    example: str = ""

    def row(self) -> str:
        """The key's row of the markdown table.

        Examples
        --------
        >>> from qcontrol.scenario.reference import Key
        >>> Key("metrics.band", (), "float", "0.02", "", "settling band").row()
        '| `metrics.band` | float | 0.02 |  | settling band |  |'
        """
        kinds = ", ".join(self.kinds)
        meaning = f"({kinds}) {self.description}" if kinds else self.description
        cells = (f"`{self.path}`", self.type, self.default, self.unit, meaning, self.example)
        return "| " + " | ".join(_cell(c) for c in cells) + " |"


def _allowed(text: str) -> tuple[str, ...]:
    """The keys the validator allows where ``text`` puts the probe key."""
    try:
        parse_scenario(text)
    except ScenarioError as error:
        message = str(error)
        if _PROBE in message and "allowed: " in message:
            names = message.rsplit("allowed: ", 1)[1]
            return tuple(name.strip() for name in names.split(","))
        raise
    raise AssertionError(f"the schema accepted the probe key in {text!r}")  # pragma: no cover


def _scenario(kind: str, task: str = "", top: str = "") -> str:
    tasks = {"saccade": "target_level: 4", "pursuit": "duration_s: 0.3, profile: {shape: ramp}",
             "scan": "levels: [0, 4], exposure_s: 0.03, move_time_s: 0.06"}
    method = {"saccade": "step", "pursuit": "pursuit", "scan": "msdsvs"}[kind]
    body = ", ".join(x for x in (f"kind: {kind}", tasks[kind], task) if x)
    return (f"{{version: 1, plant: {{preset: thesis}}, task: {{{body}}}, methods: [{method}]"
            f"{', ' + top if top else ''}}}")


def _probe_sites() -> dict[str, dict[str, tuple[str, ...]]]:
    """Every mapping of a scenario: its path -> {kind: allowed keys} ('' kind: any task)."""
    p = f"{_PROBE}: 1"
    sites: dict[str, dict[str, tuple[str, ...]]] = {
        "": {"": _allowed(_scenario("saccade", top=p))},
        "plant": {"": _allowed(_scenario("saccade").replace("{preset: thesis}",
                                                            f"{{preset: thesis, {p}}}"))},
        "task": {}, "task.cases[]": {},
    }
    for kind in KINDS:
        sites["task"][kind] = _allowed(_scenario(kind, task=p))
        sites["task.cases[]"][kind] = _allowed(_scenario(kind, task=f"cases: [{{{p}}}]"))
    sites["task.target_level"] = {"saccade": _allowed(_scenario(
        "saccade", task=f"target_level: {{from: 1, to: 2, {p}}}").replace("target_level: 4, ", ""))}
    sites["task.frames"] = {"saccade": _allowed(_scenario(
        "saccade", task=f"frames: {{rate_hz: 30, exposure_s: 0.01, count: 1, {p}}}"))}
    sites["task.profile"] = {"pursuit": _allowed(_scenario("pursuit").replace(
        "{shape: ramp}", f"{{shape: ramp, {p}}}"))}
    sites["task.exposure"] = {"pursuit": _allowed(_scenario("pursuit", task=f"exposure: {{{p}}}"))}
    sites["metrics"] = {"": _allowed(_scenario("saccade", top=f"metrics: {{{p}}}"))}
    return sites


def _plant_fields() -> dict[str, tuple[str, str]]:
    """Plant field -> (type, description), from the numpydoc ``Parameters`` of Plant."""
    doc = Plant.__doc__ or ""
    section = doc.split("Parameters\n    ----------\n", 1)[1].split("\n\n", 1)[0]
    found: dict[str, tuple[str, str]] = {}
    for match in re.finditer(r"^    (\S[^:\n]*) : ([^\n]+)\n((?:        [^\n]*\n?)*)", section, re.M):
        names, kind, text = match.groups()
        text = " ".join(text.split()).replace("``", "`")
        text = re.sub(r":data:`(\w+)`", r"`\1`", text)
        text = re.sub(r":(?:meth|func|class):`~?([\w.]+)`", r"`\1`", text)
        for name in names.split(","):
            found[name.strip()] = (kind.strip(), text)
    return found


def _unit(path: str) -> str:
    if path in _UNIT_OF:
        return _UNIT_OF[path]
    leaf = path.rsplit(".", 1)[-1]
    return next((unit for suffix, unit in _UNITS if leaf.endswith(suffix)), "")


def _flatten(value, path: str, out: dict[str, object]) -> None:
    """Every ``path -> value`` of a scenario document, lists of mappings as ``name[]``."""
    if isinstance(value, Mapping):
        for key, item in value.items():
            _flatten(item, f"{path}.{key}" if path else str(key), out)
        return
    if isinstance(value, list) and path in ("methods", "task.cases"):
        for item in value:
            _flatten(item if isinstance(item, Mapping) else {"name": item}, f"{path}[]", out)
        return
    out.setdefault(path, value)
    if path.startswith("task.cases[].") and path != "task.cases[].label":
        out.setdefault("task." + path.removeprefix("task.cases[]."), value)  # a case's keys are the task's


def shipped_examples() -> dict[str, str]:
    """``key path -> "`value` (file)"``: the first use of each key in the shipped scenarios
    (a real, validated example that changes when they do).

    Examples
    --------
    >>> from qcontrol.scenario.reference import shipped_examples
    >>> shipped_examples()["task.kind"]
    '`pursuit` (fig73_slow_ramp)'
    """
    import yaml

    found: dict[str, str] = {}
    sources = [(path.stem, yaml.safe_load(path.read_text(encoding="utf-8")))
               for path in sorted(shipped_scenarios_dir().glob("*.yaml"))]
    # plant fields the shipped files leave to a preset: the thesis preset's own values
    sources += [("preset thesis", {"plant": Plant.thesis().to_dict()}),
                ("preset thesis_third_order", {"plant": Plant.thesis(order=3).to_dict()})]
    for stem, document in sources:
        values: dict[str, object] = {}
        _flatten(document, "", values)
        for key, value in values.items():
            if key in found or isinstance(value, Mapping):
                continue
            text = value if isinstance(value, str) else yaml.safe_dump(
                value, default_flow_style=True, width=10_000).strip().removesuffix("...").strip()
            text = str(text).replace("\n", " ")
            if len(text) > 40:
                text = text[:37] + "..."
            found[key] = f"`{text}` ({stem})"
    return found


def scenario_keys() -> tuple[Key, ...]:
    """Every key a scenario may hold, in schema order, documented.

    Raises
    ------
    ValueError
        A key the validator accepts that :data:`KEY_DOCS` (or, for a plant field, the
        Plant docstring) does not describe, or a :data:`KEY_DOCS` entry the validator
        does not accept.

    Examples
    --------
    >>> from qcontrol.scenario.reference import scenario_keys
    >>> [key.path for key in scenario_keys()][:3]
    ['version', 'name', 'description']
    """
    plant_docs = _plant_fields()
    plant_defaults = {f.name: f.default for f in dataclasses.fields(Plant)}
    examples = shipped_examples()
    keys: list[Key] = []
    seen: set[str] = set()
    for site, by_kind in _probe_sites().items():
        order: dict[str, list[str]] = {}
        for kind, names in by_kind.items():
            for name in names:
                order.setdefault(name, []).append(kind)
        for name, kinds in order.items():
            if site == "task.cases[]" and name != "label":
                continue  # a case's other keys are the task's own
            path = f"{site}.{name}" if site else name
            if path in seen:
                continue
            seen.add(path)
            shown = tuple(k for k in kinds if k) if set(kinds) != set(KINDS) else ()
            if path in KEY_DOCS:
                kind_text, default, description = KEY_DOCS[path]
            elif site == "plant" and name in plant_docs:
                kind_text, description = plant_docs[name]
                value = plant_defaults.get(name, dataclasses.MISSING)
                default = ("preset's, else required" if value is dataclasses.MISSING
                           else "none" if value is None else repr(value))
            else:
                raise ValueError(f"scenario key {path!r} is accepted by the schema but not "
                                 "documented: describe it in qcontrol.scenario.reference.KEY_DOCS")
            keys.append(Key(path, shown, kind_text, default, _unit(path), description,
                            examples.get(path, "")))
        if site == "":
            keys.extend(Key(f"methods[].{n}", (), *KEY_DOCS[f"methods[].{n}"][:2],
                            "", KEY_DOCS[f"methods[].{n}"][2], examples.get(f"methods[].{n}", ""))
                        for n in ("name", "label"))
            seen |= {"methods[].name", "methods[].label"}
    stale = sorted(set(KEY_DOCS) - seen)
    if stale:
        raise ValueError(f"KEY_DOCS describes {', '.join(stale)}, which the schema no longer "
                         "accepts: remove them from qcontrol.scenario.reference")
    return tuple(keys)


def keys_markdown() -> str:
    """The key table (markdown).

    Examples
    --------
    >>> from qcontrol.scenario.reference import keys_markdown
    >>> keys_markdown().splitlines()[0]
    '| key | type | default | unit | meaning | example (first shipped use) |'
    """
    head = ["| key | type | default | unit | meaning | example (first shipped use) |",
            "|---|---|---|---|---|---|"]
    return "\n".join(head + [key.row() for key in scenario_keys()])


def metrics_markdown() -> str:
    """The metric table and each kind's default columns (markdown).

    Examples
    --------
    >>> from qcontrol.scenario.reference import metrics_markdown
    >>> "`window_switches`" in metrics_markdown()
    True
    """
    missing = sorted(set(METRICS) - set(METRIC_DOCS))
    stale = sorted(set(METRIC_DOCS) - set(METRICS))
    if missing or stale:
        raise ValueError(f"METRIC_DOCS out of step with METRICS: undocumented {missing}, "
                         f"unknown {stale} (qcontrol.scenario.reference)")
    rows = ["| name | column | task kinds | default for | meaning |", "|---|---|---|---|---|"]
    for name, spec in METRICS.items():
        kinds = ", ".join(k for k in KINDS if k in spec.kinds)
        default = ", ".join(k for k in KINDS if name in DEFAULT_METRICS[k])
        cells = (f"`{name}`", spec.header, kinds, default, METRIC_DOCS[name])
        rows.append("| " + " | ".join(_cell(c) for c in cells) + " |")
    defaults = "; ".join(f"{kind}: " + ", ".join(f"`{m}`" for m in DEFAULT_METRICS[kind])
                         for kind in KINDS)
    return "\n".join(rows) + f"\n\nDefault columns, in order: {defaults}."


def _option_type(option: Option) -> str:
    kinds = option.kind if isinstance(option.kind, tuple) else (option.kind,)
    text = " or ".join(k.__name__ for k in kinds) + (" or None" if option.optional else "")
    if option.choices:
        text += ": " + ", ".join(f"`{c}`" for c in option.choices)
    bounds = [f"≥ {option.minimum:g}" if option.minimum is not None else "",
              f"≤ {option.maximum:g}" if option.maximum is not None else ""]
    if any(bounds):
        text += " (" + ", ".join(b for b in bounds if b) + ")"
    return text


def methods_markdown() -> str:
    """The method registry and every method's options (markdown).

    Examples
    --------
    >>> from qcontrol.scenario.reference import methods_markdown
    >>> "| `msdsvs` |" in methods_markdown()
    True
    """
    rows = ["| method | tasks | designs on | what it is |", "|---|---|---|---|"]
    for method in METHODS:
        tasks = sorted(method.tasks | ({"scan"} if "saccade" in method.tasks else set()))
        note = "" if method.implementable else " (reference only: not implementable)"
        cells = (f"`{method.name}`", ", ".join(tasks), method.model, method.summary + note)
        rows.append("| " + " | ".join(_cell(c) for c in cells) + " |")
    parts = ["\n".join(rows)]
    for method in METHODS:
        if not method.options:
            parts.append(f"`{method.name}` takes no options.")
            continue
        table = [f"Options of `{method.name}`:", "", "| option | type | default | meaning |",
                 "|---|---|---|---|"]
        table += ["| " + " | ".join(_cell(c) for c in (f"`{o.name}`", _option_type(o),
                                                       f"`{o.default!r}`", o.description)) + " |"
                  for o in method.options]
        parts.append("\n".join(table))
    return "\n\n".join(parts)


def sections() -> dict[str, str]:
    """The generated sections of ``docs/scenarios.md``, by marker name.

    Examples
    --------
    >>> from qcontrol.scenario.reference import sections
    >>> sections()["keys"].startswith("| key |")
    True
    """
    return {"keys": keys_markdown(), "metrics": metrics_markdown(), "methods": methods_markdown()}


_MARKER = re.compile(r"<!-- generated: (?P<name>[\w-]+) -->\n"
                     r"(?P<body>(?:(?!<!-- (?:generated:|end generated))[\s\S])*?)\n?<!-- end generated -->")


def replace_section(text: str, name: str, body: str) -> str:
    """``text`` with the section ``name`` (between its markers) replaced by ``body``.

    Raises
    ------
    ValueError
        If ``text`` has no such section.

    Examples
    --------
    >>> from qcontrol.scenario.reference import replace_section
    >>> page = "intro\\n<!-- generated: keys -->\\nold\\n<!-- end generated -->\\nend"
    >>> replace_section(page, "keys", "new").splitlines()[2]
    'new'
    """
    matches = [m for m in _MARKER.finditer(text) if m.group("name") == name]
    if len(matches) != 1:
        raise ValueError(f"name={name!r}: expected one '<!-- generated: {name} -->' ... "
                         f"'<!-- end generated -->' section, found {len(matches)}")
    m = matches[0]
    return (text[:m.start()] + f"<!-- generated: {name} -->\n{body}\n<!-- end generated -->"
            + text[m.end():])


def generated_sections(text: str) -> dict[str, str]:
    """The generated sections found in ``text``, by name.

    Examples
    --------
    >>> from qcontrol.scenario.reference import generated_sections
    >>> generated_sections("<!-- generated: a -->\\nx\\n<!-- end generated -->")
    {'a': 'x'}
    """
    return {m.group("name"): m.group("body") for m in _MARKER.finditer(text)}
