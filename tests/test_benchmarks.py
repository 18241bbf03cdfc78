"""The benchmark suite (``python -m benchmarks``) cannot rot: every ``bench_*.py`` joins it
through ``rows(quick)``, and the quick suite's smallest case runs here (its *timings* are
not asserted — speed is measured by the suite, never in tests).  Marked slow where they
import every benchmark module; ``.ci/run`` runs them and ``python -m benchmarks --quick``."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.__main__ import Row, collect, discover, machine, main, table  # noqa: E402


@pytest.mark.slow  # imports every benchmark module (OpenCV, scikit-image, eye_vision, ...)
def test_every_benchmark_module_defines_rows():
    found = discover()
    scripts = {p.stem.removeprefix("bench_") for p in (ROOT / "benchmarks").glob("bench_*.py")}
    assert set(found) == scripts
    missing = [name for name, function in found.items() if function is None]
    assert not missing, f"bench_*.py without rows(quick): {missing}"
    assert {"simulate", "saccade", "pursuit", "deblur", "panorama", "hardware", "identify"} <= scripts


@pytest.mark.slow
@pytest.mark.parametrize("name", ["simulate", "saccade"])
def test_a_quick_case_runs_and_gives_well_formed_rows(name):
    rows, problems = collect([name], quick=True, progress=lambda _: None)
    assert not problems
    assert rows and all(isinstance(r, Row) and r.benchmark == name for r in rows)
    for row in rows:
        assert row.case and row.note
        assert row.ours_s > 0 and row.peer_s > 0 and math.isfinite(row.ratio)
    lines = table(rows)
    assert lines[0].startswith("| benchmark | case | ours [ms] | peer [ms] | peer/ours |")
    assert len(lines) == 2 + len(rows)


def test_a_failing_benchmark_is_reported_not_fatal(monkeypatch, capsys):
    import benchmarks.__main__ as suite

    def broken(quick):
        raise RuntimeError("boom")

    monkeypatch.setattr(suite, "discover", lambda: {"broken": broken, "absent": None})
    rows, problems = collect(None, quick=True, progress=lambda _: None)
    assert rows == []
    assert problems == ["broken: FAILED RuntimeError: boom",
                        "absent: skipped (bench_absent.py defines no rows(quick))"]
    assert "boom" in capsys.readouterr().err  # the traceback, for whoever runs it


@pytest.mark.slow
def test_machine_description_and_cli(tmp_path, capsys):
    lines = machine()
    assert any("logical CPUs (nproc)" in line for line in lines)
    assert any(line.startswith("load average") for line in lines)
    assert any("numpy" in line and "control" in line for line in lines)
    assert main(["--list"]) == 0
    assert "simulate" in capsys.readouterr().out.split()
    out = tmp_path / "RESULTS.md"
    assert main(["--quick", "--only", "simulate", "--output", str(out)]) == 0
    text = out.read_text()
    assert text.startswith("# Benchmark results") and "| simulate |" in text and "nproc" in text
    with pytest.raises(SystemExit):
        main(["--only", "nothing"])


@pytest.mark.parametrize("where", ["missing/RESULTS.md", "."])
def test_an_unwritable_output_is_refused_before_the_run(tmp_path, monkeypatch, capsys, where):
    import benchmarks.__main__ as suite

    monkeypatch.setattr(suite, "collect", lambda *a, **k: pytest.fail("ran before refusing"))
    with pytest.raises(SystemExit) as exit_:
        main(["--quick", "--output", str(tmp_path / where)])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith("python -m benchmarks: error: --output ")


def test_the_help_describes_the_suite_in_whole_sentences(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "in ONE table of medians and ratios" in " ".join(capsys.readouterr().out.split())
