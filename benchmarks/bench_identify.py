"""Benchmark: plant identification (``qc.identify``) vs scipy ``curve_fit`` of eq 6.

Run: ``python benchmarks/bench_identify.py [--repeats N]``.  A simulated 4-level step of the
thesis plant at 1 kHz with 0.01° Gaussian noise (1 s) is fitted by

* ours — ``qc.identify(t, y, step_levels=4)``: initial guess from the data (crossings,
  logarithmic decrement), ``least_squares`` through ``qcontrol.simulate`` with a 2-point
  Jacobian, t intervals from ``s² (JᵀJ)⁻¹``;
* peer — ``scipy.optimize.curve_fit`` on eq 6 written out in numpy, started from a guess 10 %
  off the truth (a peer that is handed the start; it has no data-driven guess and no
  intervals beyond the covariance matrix),

side by side in this process; the medians, their ratio and both answers are printed.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from scipy.optimize import curve_fit

import qcontrol as qc

T = np.arange(0.0, 1.0, 1e-3)
TRUTH = qc.Plant.second_order(14.4, 0.19)


def median_seconds(function, repeats: int) -> float:
    function()  # warm-up
    samples = []
    for _ in range(repeats):
        started = time.perf_counter()
        function()
        samples.append(time.perf_counter() - started)
    return statistics.median(samples)


def measured(seed: int = 0, t: np.ndarray = T) -> np.ndarray:
    step = qc.Timeline(times=[0.1], deltas=[4])
    return qc.simulate(TRUTH, step, t) + np.random.default_rng(seed).normal(0.0, 0.01, t.size)


def eq6(t, fn, zeta, psi, offset, start):
    """Eq 6 for a 4-level step: Ψ·4·(1 − e^{−ζωn τ}(cos ωd τ + ζ/√(1−ζ²) sin ωd τ)) + θ₀."""
    wn = 2 * np.pi * fn
    wd = wn * np.sqrt(1 - zeta**2)
    tau = np.maximum(t - start, 0.0)
    h = 1 - np.exp(-zeta * wn * tau) * (np.cos(wd * tau) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * tau))
    return offset + 4 * psi * h


def peer(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    return curve_fit(eq6, t, y, p0=[14.4 * 1.1, 0.19 * 1.1, 0.6407 * 0.9, 0.0, 0.1])[0]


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


def rows(quick: bool) -> list[tuple[str, float, float, str]]:
    t = T[:600] if quick else T
    y = measured(0, t)
    repeats = 2 if quick else 15
    ours, theirs = _side_by_side(lambda: qc.identify(t, y, step_levels=4), lambda: peer(t, y),
                                 repeats)
    fit, popt = qc.identify(t, y, step_levels=4), peer(t, y)
    return [(f"4-level step, {t.size} samples at 1 kHz, 0.01 deg noise", ours, theirs,
             f"scipy curve_fit of eq 6 from a 10 % guess; fn {fit.natural_frequency_hz:.4f} vs "
             f"{popt[0]:.4f} Hz, zeta {fit.damping_ratio:.4f} vs {popt[1]:.4f}")]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args(argv)
    y = measured()
    ours = median_seconds(lambda: qc.identify(T, y, step_levels=4), args.repeats)
    theirs = median_seconds(lambda: peer(T, y), args.repeats)
    fit, popt = qc.identify(T, y, step_levels=4), peer(T, y)
    print(f"medians over {args.repeats} runs, {T.size} samples")
    print(f"qc.identify   {ours * 1e3:8.1f} ms  fn {fit.natural_frequency_hz:.5f} Hz, zeta "
          f"{fit.damping_ratio:.5f}, {fit.gain_deg_per_level:.5f} deg/level (+ 95 % intervals)")
    print(f"curve_fit eq6 {theirs * 1e3:8.1f} ms  fn {popt[0]:.5f} Hz, zeta {popt[1]:.5f}, "
          f"{popt[2]:.5f} deg/level")
    print(f"peer / ours: {theirs / ours:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
