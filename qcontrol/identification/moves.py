"""The command's moves and the response of each on the plant its amplitude picks (§3.2.2)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from qcontrol.plant import Plant
from qcontrol.simulate import Response, simulate
from qcontrol.timeline import Timeline

__all__ = ["level_table", "predict", "split_moves"]


def split_moves(timeline: Timeline, gap_s: float) -> tuple[Timeline, ...]:
    """The timeline's moves: runs of events with no rest longer than ``gap_s`` between them.

    Each move is a timeline of its own starting at the level the previous move left, so
    :func:`qcontrol.simulate` picks its plant by its own amplitude (§3.2.2).

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.identification import split_moves
    >>> tl = qc.Timeline(times=[0.0, 0.01, 0.5, 1.0], deltas=[3, 1, -4, 16])
    >>> [(m.initial_level, m.final_level) for m in split_moves(tl, 0.1)]
    [(0, 4), (4, 0), (0, 16)]
    """
    times, deltas = timeline.times, timeline.deltas
    if times.size == 0:
        return ()
    cuts = np.flatnonzero(np.diff(times) > gap_s) + 1
    moves, level = [], timeline.initial_level
    for index in np.split(np.arange(times.size), cuts):
        move = Timeline(times=times[index], deltas=deltas[index], initial_level=level,
                        min_level=timeline.min_level, max_level=timeline.max_level)
        moves.append(move)
        level = move.final_level
    return tuple(moves)


def predict(plant: Plant, timeline: Timeline, moves: tuple[Timeline, ...], offset: float,
             t: np.ndarray) -> np.ndarray:
    """θ₀ + the simulated response: one move through :func:`qcontrol.simulate` itself; several
    moves superposed in the level coordinate, each on the plant its amplitude picks.

    Examples
    --------
    >>> import numpy as np, qcontrol as qc
    >>> from qcontrol.identification.moves import predict, split_moves
    >>> tl = qc.Timeline(times=[0.0, 1.0], deltas=[4, 12])
    >>> y = predict(qc.Plant.thesis(), tl, split_moves(tl, 0.1), 0.0, np.array([0.9, 3.0]))
    >>> (y / 0.6407).round(6).tolist()   # settled at 4, then at 16 (the 4 -> 16 move: 14.4 Hz)
    [4.0, 16.0]
    """
    if len(moves) <= 1:
        return simulate(plant, timeline, t) + offset
    levels = np.full(t.shape, float(timeline.initial_level))
    for move in moves:
        levels += Response(plant, move).levels(t) - move.initial_level
    return plant.angle_of_level(levels) + offset


def level_table(levels: Sequence[int], angles: Sequence[float], lo: int, hi: int) -> tuple:
    """Angles of every level ``lo..hi``: the fitted rest levels and level 0 (0°), linear in
    between, the end segments' slopes beyond.

    Examples
    --------
    >>> from qcontrol.identification.moves import level_table
    >>> level_table([2, 4], [1.0, 3.0], 0, 5)
    (0.0, 0.5, 1.0, 2.0, 3.0, 4.0)
    """
    known = dict(zip(levels, angles, strict=True)) | {0: 0.0}
    grid = np.array(sorted(known), dtype=float)
    values = np.array([known[int(p)] for p in grid])
    every = np.arange(lo, hi + 1, dtype=float)
    table = np.interp(every, grid, values)
    if grid.size >= 2:
        low_slope = (values[1] - values[0]) / (grid[1] - grid[0])
        high_slope = (values[-1] - values[-2]) / (grid[-1] - grid[-2])
        table = np.where(every < grid[0], values[0] + (every - grid[0]) * low_slope, table)
        table = np.where(every > grid[-1], values[-1] + (every - grid[-1]) * high_slope, table)
    return tuple(float(v) for v in table)
