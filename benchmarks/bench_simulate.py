"""Benchmark: exact modal simulation vs python-control and vs naive superposition.

Run: ``python benchmarks/bench_simulate.py``.  Prints the median of repeated runs for
each implementation, side by side in the same process, and the ratios.

Peers:
* ``control.forced_response`` on the ZOH-discretised state-space model (10 µs grid);
* naive superposition of eq 6 (one step response per switch, O(samples × switches)).
"""

from __future__ import annotations

import statistics
import time

import control
import numpy as np

import qcontrol as qc


def median_seconds(function, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def random_timeline(n: int, dt: float, horizon_ticks: int, seed: int = 0) -> qc.Timeline:
    rng = np.random.default_rng(seed)
    ticks = np.sort(rng.choice(np.arange(1, horizon_ticks), n, replace=False))
    level, deltas = 8, []
    for step in rng.choice([-1, 1], n):
        if not 0 <= level + step <= 16:
            step = -step
        level += step
        deltas.append(int(step))
    return qc.Timeline(times=ticks * dt, deltas=deltas, initial_level=8)


def main() -> None:
    plant = qc.Plant.thesis()
    dt = 1e-5
    samples = 50_000  # 0.5 s at 10 µs
    t = np.arange(samples) * dt
    sysd = control.sample_system(plant.to_state_space(), dt, method="zoh")
    x0 = np.linalg.solve(np.eye(2) - sysd.A, sysd.B[:, 0] * 8)
    print(f"{'switches':>8} {'qcontrol [ms]':>14} {'forced_response [ms]':>21} "
          f"{'naive eq 6 [ms]':>16} {'vs control':>11} {'vs naive':>9}")
    for n in (1, 20, 200, 2000):
        tl = random_timeline(n, dt, samples - 1)
        u = tl.levels_at(t).astype(float)

        def ours(tl=tl):
            return qc.simulate(plant, tl, t)

        def peer(u=u):
            return control.forced_response(sysd, t, u, X0=x0).outputs

        def naive(tl=tl):
            y = np.full(t.size, float(tl.initial_level))
            for ti, a in zip(tl.times, tl.deltas, strict=True):
                y += a * plant.step_response(t - ti)
            return plant.degrees_per_level * y

        err = np.max(np.abs(ours() - peer())) / plant.degrees_per_level
        a, b, c = (median_seconds(f, 15 if n < 2000 else 5) for f in (ours, peer, naive))
        print(f"{n:>8} {a * 1e3:>14.3f} {b * 1e3:>21.3f} {c * 1e3:>16.3f} "
              f"{b / a:>10.1f}x {c / a:>8.1f}x   (max diff {err:.1e} levels)")


if __name__ == "__main__":
    main()


def _side_by_side(ours, peer, repeats: int) -> tuple[float, float]:
    """Medians of ``ours`` and ``peer`` run in turn, round after round (a load burst on a
    shared machine hits both alike, so the ratio stays fair)."""
    ours(), peer()  # warm-up
    times: tuple[list[float], list[float]] = ([], [])
    for _ in range(repeats):
        for function, bucket in zip((ours, peer), times, strict=True):
            start = time.perf_counter()
            function()
            bucket.append(time.perf_counter() - start)
    return statistics.median(times[0]), statistics.median(times[1])


# the suite's protocol (python -m benchmarks): (case, ours median s, peer median s, note)
def rows(quick: bool) -> list[tuple[str, float, float, str]]:
    plant, dt = qc.Plant.thesis(), 1e-5
    samples = 5_000 if quick else 50_000
    t = np.arange(samples) * dt
    sysd = control.sample_system(plant.to_state_space(), dt, method="zoh")
    x0 = np.linalg.solve(np.eye(2) - sysd.A, sysd.B[:, 0] * 8)
    out = []
    for n in (20,) if quick else (20, 2000):
        tl = random_timeline(n, dt, samples - 1)
        u = tl.levels_at(t).astype(float)
        repeats = 3 if quick else 15
        ours, peer = _side_by_side(lambda tl=tl: qc.simulate(plant, tl, t),
                                   lambda u=u: control.forced_response(sysd, t, u, X0=x0), repeats)
        out.append((f"{n} switches, {samples} samples", ours, peer,
                    "control.forced_response on the ZOH model (same grid)"))
    return out
