"""Write a scenario's results to a folder: timelines, metrics, table and plots."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from qcontrol.files import write_whole
from qcontrol.scenario.names import slug
from qcontrol.scenario.run import ScenarioResult
from qcontrol.timeline import Timeline

__all__ = ["slug", "write_outputs"]  # slug re-exported from .names


def write_outputs(result: ScenarioResult, folder: str | Path) -> list[Path]:
    """Write ``<case>__<method>.timeline.json``, ``metrics.json``, ``table.md`` and one
    ``<case>.png`` per case (all methods overlaid) into ``folder``; return the paths.
    Each file is written whole (:func:`qcontrol.files.write_whole`).

    Examples
    --------
    >>> import tempfile, qcontrol as qc
    >>> from qcontrol.scenario import parse_scenario
    >>> result = qc.run_scenario(parse_scenario(
    ...     "{version: 1, plant: {preset: thesis}, task: {kind: saccade, target_level: 2},"
    ...     " methods: [step]}"))
    >>> sorted(p.name for p in write_outputs(result, tempfile.mkdtemp()))
    ['0-2.png', '0-2__step.timeline.json', 'metrics.json', 'table.md']
    """
    from qcontrol.plots import pursuit_figure, response_figure  # matplotlib: only to write

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    scenario = result.scenario
    for r in result.results:
        if isinstance(r.command, Timeline):
            path = folder / f"{slug(r.case)}__{slug(r.method)}.timeline.json"
            write_whole(path, lambda p, c=r.command: p.write_text(c.to_json(), encoding="utf-8"))
            written.append(path)
    path = folder / "metrics.json"
    text = json.dumps(result.to_dict(), indent=2)
    write_whole(path, lambda p: p.write_text(text, encoding="utf-8"))
    written.append(path)
    path = folder / "table.md"
    header = f"# {scenario.name}\n\n{scenario.description}\n\nSource: `{scenario.source}`\n\n"
    notes = [f"- {r.case} / {r.method}: {note}" for r in result.results for note in r.notes]
    body = result.to_markdown() + ("\n\nNotes:\n" + "\n".join(notes) if notes else "")
    write_whole(path, lambda p: p.write_text(header + body + "\n", encoding="utf-8"))
    written.append(path)
    for label, task in scenario.cases:
        entries = [(r.method, r.evaluation_plant, r.command) for r in result.results
                   if r.case == label and r.command is not None]
        if not entries:
            continue
        title = f"{scenario.name}: {label}"
        if task.kind == "pursuit" and all(isinstance(c, Timeline) for _, _, c in entries):
            start = float(entries[0][1].angle_of_level(task.start_level))
            fig = pursuit_figure(entries, reference=lambda t, p=task.profile, s=start: s + p(t),
                                 exposure=task.window, horizon=scenario.metrics.horizon_s,
                                 title=title)
        else:
            fig = response_figure(entries, horizon=scenario.metrics.horizon_s,
                                  exposures=getattr(task, "exposures", ()), title=title)
        path = folder / f"{slug(label)}.png"
        write_whole(path, lambda p, f=fig: f.savefig(p, dpi=110, format="png"))
        written.append(path)
        robust = [(r.method, int(r.metrics["n_switches"]), r.metrics["last_switch_ms"] / 1e3,
                   r.metrics["robust_residual_pct"]) for r in result.results
                  if r.case == label and r.success
                  and all(np.isfinite(r.metrics.get(k, np.nan))
                          for k in ("n_switches", "last_switch_ms", "robust_residual_pct"))]
        if task.kind == "saccade" and len(robust) > 1:  # the trade-off, where the metrics give it
            from qcontrol.plots.saccade import robustness_figure

            fig = robustness_figure(robust, title=f"{title}: time / switches / robustness")
            path = folder / f"{slug(label)}.robustness.png"
            write_whole(path, lambda p, f=fig: f.savefig(p, dpi=110, format="png"))
            written.append(path)
    return written
