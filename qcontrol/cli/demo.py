"""``qcontrol demo``: every shipped scenario and vision experiment into one folder, with
``report.md`` and ``report.html`` setting the thesis's figures beside ours.

The folder is self-contained: each scenario's outputs in ``<scenario>/``, the vision
experiments in ``vision/`` (tables, ``<name>.json``, PNGs), the side analyses' figures in
``side/``; both reports link them relatively.  ``--quick`` runs the same sections at lower
resolution: sweeps of many cases keep four (plus those the thesis table needs), the
jointly-optimised "rms timings" variants are left out, and the vision experiments run
their quick cases.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import os
import sys
import time
from pathlib import Path

from qcontrol.cli import COMMANDS
from qcontrol.cli.support import output_path

__all__ = ["add_demo_command", "quick_scenario"]

#: most cases a sweep keeps under ``--quick`` (besides those the thesis table reads)
QUICK_CASES = 4


def _progress(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def _referenced(thesis) -> dict[str, set[tuple[str, str]]]:
    """scenario name -> {(case, method)} the thesis table reads."""
    out: dict[str, set[tuple[str, str]]] = {}

    def walk(key) -> None:
        if isinstance(key, dict):
            for value in key.values():
                if isinstance(value, list) and value and isinstance(value[0], (list, dict)):
                    for k in value:
                        walk(k)
                elif isinstance(value, (list, tuple, dict)):
                    walk(value)
        elif isinstance(key, (list, tuple)) and len(key) >= 4 and key[0] == "scenario":
            out.setdefault(key[1], set()).add((key[2], key[3]))

    for figure in thesis.figures:
        walk(figure.ours)
    return out


def quick_scenario(scenario, keep: set[tuple[str, str]] = frozenset()):
    """The ``--quick`` version of ``scenario``: at most :data:`QUICK_CASES` evenly spaced
    cases (plus the ``(case, method)`` pairs in ``keep``), without the methods whose
    ``objective`` is ``"rms"`` (jointly optimised timings) unless kept.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.cli.demo import quick_scenario
    >>> s = qc.load_scenario(qc.scenario.shipped_scenarios_dir() / "saccade_sweep.yaml")
    >>> [label for label, _ in quick_scenario(s, {("0->4", "step")}).cases]
    ['0->1', '0->4', '0->6', '0->11', '0->16']
    """
    import numpy as np

    kept_cases = {case for case, _ in keep}
    kept_methods = {method for _, method in keep}
    cases = scenario.cases
    if len(cases) > QUICK_CASES:
        spaced = {int(round(i)) for i in np.linspace(0, len(cases) - 1, QUICK_CASES)}
        cases = tuple(c for i, c in enumerate(cases) if i in spaced or c[0] in kept_cases)
    methods = tuple(m for m in scenario.methods
                    if m.options.get("objective") != "rms" or m.label in kept_methods)
    return dataclasses.replace(scenario, cases=cases, methods=methods)


def _load_average() -> str:
    try:
        return " / ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:  # pragma: no cover - not on every platform
        return "n/a"


def _images(folder: Path, base: Path) -> list[str]:
    return [f"![{p.stem}]({p.relative_to(base).as_posix()})" for p in sorted(folder.glob("*.png"))]


def _side_analyses(out: Path) -> list[str]:
    """The mount's transmissibility (eq 35, Fig 61): figure, data and report section."""
    from qcontrol.plant import Plant
    from qcontrol.plots.transmissibility import transmissibility_figure
    from qcontrol.transmissibility import isolation_frequency_hz, transmissibility, transmissibility_peak

    plant = Plant.thesis()
    side, results = out / "side", out / "results"
    side.mkdir(exist_ok=True)
    results.mkdir(exist_ok=True)
    transmissibility_figure(plant).savefig(side / "transmissibility.png", dpi=100)
    peak_hz, peak = transmissibility_peak(plant)
    probes = {"frame rate 30 Hz": 30.0, "frame rate 10.4 Hz": 10.4, "100 Hz": 100.0, "1 kHz": 1000.0}
    gains = {name: float(transmissibility(plant, f)) for name, f in probes.items()}
    data = {"plant": plant.to_dict(), "peak_hz": peak_hz, "peak_gain": peak,
            "isolation_hz": isolation_frequency_hz(plant), "gain": gains}
    (results / "transmissibility.json").write_text(json.dumps(data, indent=1), encoding="utf-8")
    rows = [f"| {name} | {gain:.4g} |" for name, gain in gains.items()]
    return ["## Side analysis: transmissibility of the mount (§5.5, eq 35, Fig 61)", "",
            f"The base-excited 2nd-order model of the thesis plant ({plant.natural_frequency_hz:g} Hz, "
            f"zeta {plant.damping_ratio:g}): |T| peaks at {peak:.3g} at {peak_hz:.2f} Hz and falls below 1 "
            f"above sqrt(2) fn = {isolation_frequency_hz(plant):.2f} Hz, so knocks and vibration well above "
            "the mode barely move the camera, as Fig 61 concludes; near 14 Hz they are amplified "
            "(`qcontrol.transmissibility`, checked against python-control's frequency response).", "",
            "| base motion at | camera / base |", "|---|---|", *rows, "",
            "![transmissibility](side/transmissibility.png)", ""]


def _cmd_demo(args: argparse.Namespace) -> int:
    # the library is imported here, not at the top, so ``qcontrol demo --help`` stays light
    from qcontrol.report import (
        ComputedResults,
        compare,
        comparison_markdown,
        headline_markdown,
        load_thesis,
        markdown_to_html,
    )
    from qcontrol.scenario import load_scenario, run_scenario, shipped_scenarios_dir
    from qcontrol.scenario.names import slug
    from qcontrol.scenario.outputs import write_outputs

    started, cpu_started = time.perf_counter(), time.process_time()
    thesis = load_thesis()
    folder = Path(args.scenarios) if args.scenarios else shipped_scenarios_dir()
    files = sorted(folder.glob("*.yaml"))
    if not files:
        raise ValueError(f"{folder}: no *.yaml scenarios found")
    out = output_path(args.output, "-o", folder=True)
    out.mkdir(parents=True, exist_ok=True)
    referenced = _referenced(thesis)
    sections: list[str] = []
    failures = 0
    for k, path in enumerate(files, 1):
        step, step_cpu = time.perf_counter(), time.process_time()
        scenario = load_scenario(path)
        if args.quick:
            scenario = quick_scenario(scenario, referenced.get(scenario.name, set()))
        _progress(f"[{k}/{len(files)}] {scenario.name}: {len(scenario.cases)} case(s) x "
                  f"{len(scenario.methods)} method(s)")
        result = run_scenario(scenario)
        write_outputs(result, out / scenario.name)
        failures += sum(not r.success for r in result.results)
        _progress(f"    done in {time.perf_counter() - step:.1f} s ({time.process_time() - step_cpu:.1f} s CPU)"
                  f" -> {out / scenario.name}")
        figures = [f"![{label}]({scenario.name}/{slug(label)}.png)" for label, _ in scenario.cases
                   if (out / scenario.name / f"{slug(label)}.png").exists()]
        sections += [f"## {scenario.name}", "", scenario.description, "",
                     f"Plant: {scenario.plant.describe()}. Outputs: [`{scenario.name}/`]"
                     f"({scenario.name}/table.md).", "", result.to_markdown(), "", *figures, ""]
    scenario_seconds = time.perf_counter() - started
    vision: list[str] = []
    if not args.no_vision:
        vision = _vision_section(out, quick=args.quick)
    _progress("side analyses: transmissibility of the mount")
    side = _side_analyses(out)
    _progress("report: thesis figures beside ours")
    comparisons = compare(thesis, ComputedResults.from_folder(out), quick=args.quick)
    elapsed, cpu = time.perf_counter() - started, time.process_time() - cpu_started
    mode = "--quick (lower resolution)" if args.quick else "full"
    stamp = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    report = ["# qcontrol demo: the thesis reproduced", "",
              f"Run {stamp}, {mode}{', no vision experiments' if args.no_vision else ''}: "
              f"{elapsed:.0f} s wall ({scenario_seconds:.0f} s of scenarios), {cpu:.0f} s CPU, load average "
              "at the end "
              f"{_load_average()} (1/5/15 min). Scenarios from `{folder}`. Every number below is "
              f"computed by this run; the thesis's figures come from `qcontrol/report/thesis.yaml`.", "",
              "## Headline: the thesis's figures and ours", "",
              "Ratio = ours / thesis; for a range or a claim stated in words, whether ours meets it. "
              "The thesis measured hardware; ours are exact simulations of its identified models "
              "(see each section's last column).", "",
              headline_markdown(comparisons), "",
              "# Thesis vs ours, experiment by experiment", "",
              comparison_markdown(thesis, comparisons), *side,
              "# Scenarios", "", *sections, *vision]
    text = "\n".join(report)
    (out / "report.md").write_text(text, encoding="utf-8")
    (out / "report.html").write_text(markdown_to_html(text, title="qcontrol demo report"), encoding="utf-8")
    _progress(f"demo done in {elapsed:.1f} s wall, {cpu:.1f} s CPU (load average {_load_average()})")
    print(out / "report.md")
    print(out / "report.html")
    if failures:
        _progress(f"{failures} (case, method) pair(s) could not be designed; see report.md")
        return 1
    return 0


def _vision_section(out: Path, *, quick: bool) -> list[str]:
    """Run the eye_vision experiments into ``out/vision``; their sections for the report."""
    from eye_vision.experiments import run_all  # the vision side, imported only when run

    folder = out / "vision"
    started = time.perf_counter()
    _progress(f"vision experiments -> {folder}{' (quick)' if quick else ''}")
    results = run_all(folder, progress=_progress, quick=quick)
    _progress(f"    done in {time.perf_counter() - started:.1f} s -> {folder}")
    lines = ["# Vision experiments (eye_vision)", "",
             f"Images and tables in [`{folder.name}/`]({folder.name}/); each experiment is also "
             "`eye-vision experiment NAME -o DIR`.", ""]
    for result in results:
        section = result.to_markdown().replace("## ", "## vision: ", 1)
        pictures = [f"![{key}](vision/{result.name}_{key}.png)" for key in result.images]
        lines += [section, "", *pictures, ""]
    return lines


def add_demo_command(sub, help_text: str = COMMANDS["demo"]) -> None:
    """Register ``demo`` on the ``qcontrol`` subparsers.

    Examples
    --------
    >>> import argparse
    >>> from qcontrol.cli.demo import add_demo_command
    >>> parser = argparse.ArgumentParser(prog="qcontrol")
    >>> add_demo_command(parser.add_subparsers(dest="command"), "run everything")
    >>> parser.parse_args(["demo", "--quick"]).quick
    True
    """
    p = sub.add_parser("demo", help=help_text)
    p.add_argument("-o", "--output", default="qcontrol-demo", help="output folder")
    p.add_argument("--scenarios", help="folder of scenarios (default: the shipped ones)")
    p.add_argument("--no-vision", action="store_true",
                   help="skip the vision experiments (eye_vision: deblurring, OCR, panoramas)")
    p.add_argument("--quick", action="store_true",
                   help="the same sections at lower resolution (fewer cases, quick vision experiments)")
    p.set_defaults(run=_cmd_demo)
