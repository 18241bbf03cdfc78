"""Start-up time of the command-line tools (issue 9, item 15), with a peer in the same run.

Each command is run as the console script runs it (``from <pkg>.cli import main``) in a
fresh interpreter; the peer is the bare interpreter (``python -c pass``), so the ratio
says how much the toolbox adds to Python's own start-up.  Runs are interleaved and the
median of ``--repeat`` is printed.

    python benchmarks/bench_startup.py [--repeat 5]

Every line also says whether it is within the 0.3 s budget.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

#: every subcommand of both tools, as ``<tool> <subcommand> --help`` (issue 9, item 15: each
#: must start in 0.3 s or less on a quiet machine)
SUBCOMMANDS = {
    "qcontrol": ("simulate", "design", "compare", "demo", "methods", "export", "send",
                 "link-test", "emulate", "sensitivity"),
    "eye_vision": ("motion", "camera", "psf", "render", "deblur", "evaluate", "experiment",
                   "panorama"),
}
COMMANDS = [(package, [flag]) for package in SUBCOMMANDS for flag in ("--help", "--version")]
COMMANDS += [(package, [name, "--help"]) for package, names in SUBCOMMANDS.items()
             for name in names]

#: the start-up budget of a ``--help`` / ``--version`` call (issue 9, item 15)
BUDGET_S = 0.3


def wall(code: str, args: list[str]) -> float:
    started = time.perf_counter()
    subprocess.run([sys.executable, "-c", code, *args], capture_output=True, check=False)
    return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    repeat = parser.parse_args().repeat
    peer = []
    runs: dict[str, list[float]] = {f"{p} {' '.join(a)}": [] for p, a in COMMANDS}
    for _ in range(repeat):
        peer.append(wall("pass", []))
        for package, args in COMMANDS:
            code = f"import sys; from {package}.cli import main; sys.exit(main())"
            runs[f"{package} {' '.join(args)}"].append(wall(code, args))
    base = statistics.median(peer)
    print(f"{'python -c pass (peer)':28s} median {base:.3f} s")
    for label, times in runs.items():
        median = statistics.median(times)
        verdict = "ok" if median <= BUDGET_S else "OVER 0.3 s"
        print(f"{label.replace('_', '-'):28s} median {median:.3f} s  ({median / base:.1f} x peer)"
              f"  {verdict}")


if __name__ == "__main__":
    main()


# the suite's protocol (python -m benchmarks): (case, ours median s, peer median s, note)
def rows(quick: bool) -> list[tuple[str, float, float, str]]:
    repeat = 1 if quick else 5
    chosen = COMMANDS[:1] if quick else COMMANDS
    peer, runs = [], {f"{p} {' '.join(a)}": [] for p, a in chosen}
    for _ in range(repeat):
        peer.append(wall("pass", []))
        for package, args in chosen:
            code = f"import sys; from {package}.cli import main; sys.exit(main())"
            runs[f"{package} {' '.join(args)}"].append(wall(code, args))
    base = statistics.median(peer)
    return [(label.replace("_", "-"), statistics.median(times), base,
             "bare interpreter: python -c pass (ratio < 1: what the tool adds)")
            for label, times in runs.items()]
