"""The documentation against the code (issue 9, item 14): the generated sections are
current, every key / option / metric / flag that exists is documented, and every key and
flag the docs show exists."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import pytest
import yaml

from qcontrol.cli.reference import cli_markdown, commands, pages
from qcontrol.scenario import METRICS
from qcontrol.scenario import reference as ref
from qcontrol.synth import METHODS, get_method

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PROGRAMS = ("qcontrol", "eye-vision")


def _doc_files() -> list[Path]:
    return sorted(DOCS.rglob("*.md")) + [ROOT / "README.md"]


def _all_text() -> str:
    return "\n".join(path.read_text(encoding="utf-8") for path in _doc_files())


# ------------------------------------------------------------- reading the docs
_FENCE = re.compile(r"^(```+|~~~+)(\w*)[^\n]*\n(.*?)^\1\s*$", re.M | re.S)


def fenced_blocks(text: str, language: str | None = None) -> list[str]:
    """The bodies of the fenced code blocks of ``text`` (of one language, if given)."""
    return [m.group(3) for m in _FENCE.finditer(text) if language is None or m.group(2) == language]


def command_snippets(text: str) -> list[str]:
    """Every shell-like snippet of ``text``: inline code spans outside fences, and the lines
    of fenced blocks that are not python/yaml/json (split at ``&&``, ``|``, ``;``; comments
    dropped)."""
    snippets = []
    prose = _FENCE.sub("", text)
    snippets += re.findall(r"`([^`\n]+)`", prose)
    for m in _FENCE.finditer(text):
        if m.group(2) in ("python", "yaml", "json", "pycon", "c", "text"):
            continue
        for line in m.group(3).splitlines():
            line = re.sub(r"\s#.*$", "", line).removeprefix("$ ").strip()
            snippets.append(line)
    parts = []
    for snippet in snippets:
        parts += [p.strip() for p in re.split(r"&&|\||;", snippet) if p.strip()]
    return parts


def _parsers() -> dict[tuple[str, str], argparse.ArgumentParser]:
    return {(prog, name): parser for prog, name, parser in commands()}


def _flags(parser: argparse.ArgumentParser) -> set[str]:
    return {s for action in parser._actions for s in action.option_strings}


def documented_flags(snippets: list[str], subcommands: dict[str, str]) -> list[tuple[str, str, str]]:
    """``(program, subcommand, flag)`` for every flag written after a command name:
    ``qcontrol compare FILE --format json`` or ``compare --format`` (a subcommand name is
    enough: no two programs share one)."""
    found = []
    for snippet in snippets:
        tokens = snippet.split()
        if not tokens:
            continue
        if tokens[0] in PROGRAMS:
            prog, rest = tokens[0], tokens[1:]
            sub = rest[0] if rest and rest[0] in subcommands else ""
            rest = rest[1:] if sub else rest
        elif tokens[0] in subcommands:
            prog, sub, rest = subcommands[tokens[0]], tokens[0], tokens[1:]
        else:
            continue
        for token in rest:
            token = token.split("=", 1)[0].rstrip(".,):;")
            if re.fullmatch(r"--?[A-Za-z][\w-]*", token):
                found.append((prog, sub, token))
    return found


def _subcommand_programs() -> dict[str, str]:
    names: dict[str, str] = {}
    for prog, name in _parsers():
        assert name not in names, f"{name} is a subcommand of two programs"
        names[name] = prog
    return names


def undocumented_flags(parsers: dict[tuple[str, str], argparse.ArgumentParser], text: str) -> list[str]:
    """Flags of ``parsers`` that no ``### `prog sub``` section of ``text`` lists in a
    backticked table cell."""
    missing = []
    for (prog, name), parser in parsers.items():
        section = re.search(rf"^### `{re.escape(prog)} {re.escape(name)}`\n(.*?)(?=^### |\Z)", text,
                            re.M | re.S)
        body = section.group(1) if section else ""
        for flag in sorted(_flags(parser) - {"-h", "--help"}):
            if not re.search(rf"^\|[^\n]*`{re.escape(flag)}`", body, re.M):
                missing.append(f"{prog} {name} {flag}")
    return missing


# ------------------------------------------------------------------ (a) generated
def test_generated_sections_are_current():
    """The committed tables equal what the generator prints now (regenerate with
    ``python -m qcontrol.cli.reference``)."""
    stale = [str(path.relative_to(ROOT)) for path, (old, new) in pages(DOCS).items() if old != new]
    assert not stale, f"stale generated sections in {stale}: run python -m qcontrol.cli.reference"


def test_each_page_has_its_sections():
    found = {name for path in DOCS.glob("*.md")
             for name in ref.generated_sections(path.read_text(encoding="utf-8"))}
    assert found == {"keys", "metrics", "methods", "cli"}


def test_the_check_mode_reports_a_stale_page(tmp_path, capsys):
    from qcontrol.cli.reference import main

    for name in ("cli.md", "scenarios.md"):
        (tmp_path / name).write_text((DOCS / name).read_text(encoding="utf-8"), encoding="utf-8")
    assert main(["--docs", str(tmp_path), "--check"]) == 0
    page = tmp_path / "scenarios.md"
    page.write_text(page.read_text(encoding="utf-8").replace("| `window_switches` |", "| `gone` |"),
                    encoding="utf-8")
    assert main(["--docs", str(tmp_path), "--check"]) == 1
    assert "scenarios.md: generated sections are stale" in capsys.readouterr().err
    assert main(["--docs", str(tmp_path)]) == 0  # rewrite
    assert main(["--docs", str(tmp_path), "--check"]) == 0
    assert "| `window_switches` |" in page.read_text(encoding="utf-8")


def test_a_key_the_schema_accepts_without_a_description_is_an_error(monkeypatch):
    docs = dict(ref.KEY_DOCS)
    del docs["task.pulses"]
    monkeypatch.setattr(ref, "KEY_DOCS", docs)
    with pytest.raises(ValueError, match="'task.pulses' is accepted by the schema but not documented"):
        ref.scenario_keys()


def test_a_description_of_a_key_the_schema_refuses_is_an_error(monkeypatch):
    monkeypatch.setattr(ref, "KEY_DOCS", {**ref.KEY_DOCS, "task.colour": ("str", "", "gone")})
    with pytest.raises(ValueError, match="task.colour, which the schema no longer accepts"):
        ref.scenario_keys()


def test_a_metric_without_a_description_is_an_error(monkeypatch):
    docs = dict(ref.METRIC_DOCS)
    del docs["window_switches"]
    monkeypatch.setattr(ref, "METRIC_DOCS", docs)
    with pytest.raises(ValueError, match="undocumented \\['window_switches'\\]"):
        ref.metrics_markdown()


def test_the_keys_are_asked_of_the_validator():
    """Every listed key is accepted where it is listed: a scenario using it parses (or is
    refused for its value, never as an unknown key)."""
    paths = {key.path for key in ref.scenario_keys()}
    # the omissions issue 9 item 14 found, now listed
    assert {"plant.units_per_actuator", "task.profile.times", "task.profile.values",
            "task.target_level.from", "task.cases[].label", "task.frames.start_s"} <= paths
    from qcontrol.scenario import parse_scenario

    scenario = parse_scenario("""
version: 1
plant: {preset: thesis, units_per_actuator: 16}
task:
  kind: pursuit
  duration_s: 0.4
  profile: {shape: samples, times: [0, 0.2, 0.4], values: [0, 0.5, 0.6]}
methods: [pursuit]
""")
    assert scenario.cases[0][1].profile.shape == "samples"
    down = parse_scenario("{version: 1, plant: {preset: thesis}, task: {kind: saccade, start_level: 16,"
                          " target_level: {from: 15, to: 13}}, methods: [step]}")
    assert [label for label, _ in down.cases] == ["16->15", "16->14", "16->13"]


# --------------------------------------------------- (b) existing -> documented
def test_every_flag_is_documented():
    assert undocumented_flags(_parsers(), _all_text()) == []


def test_every_argument_has_a_help_text():
    missing = [f"{prog} {name} {a.option_strings or a.dest}" for (prog, name), p in _parsers().items()
               for a in p._actions if not a.help]
    assert not missing, f"arguments without help (the CLI reference would be empty): {missing}"


def test_every_key_option_and_metric_is_documented():
    text = _all_text()
    missing = [key.path for key in ref.scenario_keys() if f"`{key.path}`" not in text]
    missing += [f"{m.name}.{o.name}" for m in METHODS for o in m.options
                if not re.search(rf"^\| `{o.name}` \|", text, re.M)]
    missing += [name for name in METRICS if f"`{name}`" not in text]
    assert not missing


def test_the_undocumented_flag_check_catches_a_new_flag():
    """The checker itself: a flag added to a parser but not to the page is reported."""
    parsers = _parsers()
    compare = parsers[("qcontrol", "compare")]
    parsers[("qcontrol", "compare")] = copy = argparse.ArgumentParser(prog="qcontrol compare")
    for action in compare._actions:
        if action.option_strings and action.option_strings != ["-h", "--help"]:
            copy.add_argument(*action.option_strings, help=action.help, action="store_true")
    copy.add_argument("--brand-new", action="store_true", help="not in the docs")
    assert undocumented_flags(parsers, _all_text()) == ["qcontrol compare --brand-new"]


# --------------------------------------------------- (b) documented -> existing
def test_every_documented_flag_exists():
    parsers = _parsers()
    top = {"--version", "--help", "-h"}
    wrong = []
    for path in _doc_files():
        for prog, sub, flag in documented_flags(command_snippets(path.read_text(encoding="utf-8")),
                                                _subcommand_programs()):
            known = _flags(parsers[(prog, sub)]) if sub else top
            if flag not in known:
                wrong.append(f"{path.name}: {prog} {sub} {flag}".replace("  ", " "))
    assert not wrong, f"documented flags that do not exist: {wrong}"


def test_the_documented_flag_check_reads_spans_and_blocks():
    text = ("Run `compare --format json` or\n\n```bash\nqcontrol export t.json --tick 10us -o t.h"
            "  # C header\neye-vision psf t.json --exposure 0 1 && qcontrol --version\n```\n")
    found = documented_flags(command_snippets(text), _subcommand_programs())
    assert found == [("qcontrol", "compare", "--format"), ("qcontrol", "export", "--tick"),
                     ("qcontrol", "export", "-o"), ("eye-vision", "psf", "--exposure"),
                     ("qcontrol", "", "--version")]


def _known_paths() -> set[str]:
    return {key.path for key in ref.scenario_keys()}


def scenario_key_paths(data: object, path: str = "") -> list[str]:
    """The key paths of a scenario-like YAML mapping (lists as ``[]``), with method
    options as ``methods[].<option>@<method>``."""
    found = []
    if isinstance(data, dict):
        for key, value in data.items():
            if key == "...":  # an elided mapping in a schema sketch
                continue
            here = f"{path}.{key}" if path else str(key)
            found.append(here)
            if here == "methods" and isinstance(value, list):
                for item in value:
                    if isinstance(item, dict):
                        found += [f"methods[].{k}@{item.get('name')}" for k in item]
            elif isinstance(value, list):
                for item in value:
                    found += scenario_key_paths(item, f"{here}[]")
            else:
                found += scenario_key_paths(value, here)
    return found


def unknown_scenario_keys(data: object) -> list[str]:
    known = _known_paths()
    unknown = []
    for path in scenario_key_paths(data):
        path = re.sub(r"^evaluation_plant\.", "plant.", path)
        if path.startswith("methods[]."):
            key, method = path.removeprefix("methods[].").split("@")
            if key in ("name", "label"):
                continue
            try:
                options = {o.name for o in get_method(method).options}
            except ValueError:
                unknown.append(f"methods: unknown method {method!r}")
                continue
            if key not in options:
                unknown.append(f"methods[].{key} (option of {method})")
            continue
        path = re.sub(r"^task\.cases\[\]\.(?!label$)", "task.", path)
        if path not in known:
            unknown.append(path)
    return unknown


def _scenario_blocks():
    for path in _doc_files():
        for block in fenced_blocks(path.read_text(encoding="utf-8"), "yaml"):
            data = yaml.safe_load(block)
            if isinstance(data, dict) and {"version", "task", "methods"} & set(data):
                yield path, data


def test_every_documented_scenario_key_exists():
    blocks = list(_scenario_blocks())
    assert len(blocks) >= 2  # the schema sketch and the example of docs/scenarios.md at least
    wrong = [f"{path.name}: {key}" for path, data in blocks for key in unknown_scenario_keys(data)]
    for path, data in blocks:
        include = (data.get("metrics") or {}).get("include", [])
        wrong += [f"{path.name}: metric {name}" for name in include if name not in METRICS]
    assert not wrong, f"documented scenario keys the schema does not accept: {wrong}"


def test_the_key_check_catches_a_misspelt_key():
    data = yaml.safe_load("version: 1\nplant: {preset: thesis, dampnig_ratio: 0.2}\n"
                          "task: {kind: saccade, target_level: 4, cases: [{label: a, frame: {}}]}\n"
                          "methods: [step, {name: msdsvs, objectiv: min_time}]\n")
    assert unknown_scenario_keys(data) == ["plant.dampnig_ratio", "task.frame",
                                          "methods[].objectiv (option of msdsvs)"]


def test_the_cli_reference_lists_every_subcommand():
    text = cli_markdown()
    assert [f"### `{prog} {name}`" in text for prog, name in _parsers()].count(False) == 0


def test_every_documented_numeric_default_is_the_one_the_validator_uses():
    """The key table's defaults are text in KEY_DOCS: each number written there must be what
    ``parse_scenario`` fills in when the key is left out (so a changed schema default
    fails here instead of leaving the reference wrong)."""
    from qcontrol.scenario import parse_scenario

    def number(text: str) -> float | None:
        try:
            return float(text)
        except ValueError:
            return None

    documented = {path: number(default) for path, (_, default, _) in ref.KEY_DOCS.items()
                  if number(default) is not None}
    base = "version: 1\nplant: {preset: thesis}\n"
    saccade = parse_scenario(base + "methods: [step]\ntask: {kind: saccade, target_level: 4, "
                             "frames: {rate_hz: 30, exposure_s: 0.01, count: 2}}\n")
    pursuit = parse_scenario(base + "methods: [pursuit]\ntask: {kind: pursuit, duration_s: 0.4, "
                             "profile: {shape: ramp}, exposure: {end: 0.3}}\n")
    curve = parse_scenario(base + "methods: [pursuit]\ntask: {kind: pursuit, duration_s: 0.4, "
                           "profile: {shape: s_curve}}\n").cases[0][1]
    (_, jump), (_, track) = saccade.cases[0], pursuit.cases[0]
    used = {"task.start_level": jump.start_level, "task.frames.start_s": jump.exposures[0].start,
            "task.exposure.start": track.exposure.start, "metrics.band": saccade.metrics.band,
            "metrics.sample_period_s": saccade.metrics.sample_period_s,
            "metrics.still_threshold_deg": saccade.metrics.still_threshold_deg,
            "task.profile.jerk_fraction": curve.profile.jerk_fraction}
    assert track.start_level == jump.start_level
    assert documented.keys() == used.keys(), "a numeric default without a check here"
    assert {path: pytest.approx(value) for path, value in documented.items()} == used
