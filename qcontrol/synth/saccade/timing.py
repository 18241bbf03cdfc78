"""Switch instants of a fixed amplitude pattern: the *closure problem* in the angle domain.

With the damped phase ``θ = ωd t`` and ``κ = σ/ωd = ζ/√(1−ζ²)``, the residual vibration
of the command ``Σ Aᵢ 1(t − tᵢ)`` vanishes iff (eqs 62–63 with damping, multiplied by
``e^{σ t_N}`` and conjugated)

``R = Σᵢ Aᵢ e^{(κ + j) θᵢ} = 0``  — every switch is a vector on a logarithmic spiral
(Fig 83's complex plane, dashed lines) and the vectors must close.

Every search of this package reduces to batches of the same two-unknown problem

``α + β e^{(κ+j)θ} + γ e^{(κ+j)T} = 0``,  unknowns ``(θ, T)``, ``θ ≥ θ_min``, ``T ≥ θ + gap``,

with complex constants ``α`` (switches fixed at 0), ``β`` (switches moving with ``θ``)
and ``γ`` (switches moving with ``T``).  Because ``κ > 0`` the modulus fixes ``T`` for
every ``θ``: ``|γ| e^{κT} = |α + β e^{(κ+j)θ}|``, so ``T(θ) = ln(|w(θ)|/|γ|)/κ`` with
``w = −(α + β e^{(κ+j)θ})``; what is left is one real equation, the phase condition
``Im q(θ) = 0`` with ``q = w γ̄ e^{−jT(θ)}/(|w||γ|)`` and ``Re q = +1`` at a root.

All roots in ``[θ_min, θ_max]`` are located by a sign-change scan on a grid (vectorised
over the whole batch), completed by a parabola test at every local minimum of ``|Im q|``
(a pair of roots inside one grid cell), and refined with :func:`scipy.optimize.brentq`.
The scan is lazy: cells are sorted by a lower estimate of their ``T`` so a caller that
wants the earliest admissible root refines only the few cells that can still win.
"""

from __future__ import annotations

import cmath
import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from qcontrol.plant import Plant

__all__ = ["Cell", "ClosureBatch", "Oscillator", "Root", "closure_cells", "refine"]

_ENDPOINT_ZERO = 1e-12  # |sin(phase miss)| treated as a root at a cell endpoint
_XTOL = 1e-15  # rad: brentq tolerance on θ (≈ 1e-17 s)
_ACCEPT = 1e-9  # relative closure error above which a refined root is rejected
_CHUNK = 400_000  # grid points evaluated at once (memory bound)
_STEEP = math.pi / 4  # largest bound on the phase-miss change across one scanned cell (rad)
_SPLIT = 32  # parts a steep cell is split into
_PARTS = np.linspace(0.0, 1.0, _SPLIT + 1)
_DEPTH = 8  # most successive splits (32**8: far below any root spacing that matters)


@dataclass(frozen=True)
class Oscillator:
    """The oscillatory mode a saccade must null: decay ``σ`` and damped frequency ``ωd``.

    For a second-order plant these are ``ζωn`` and ``ωn√(1−ζ²)`` (eq 6); for a
    third-order plant (eq 41) they are those of its complex pole pair, so the same
    zero-vibration condition applies with *that model's* ``ωn, ζ``.

    Examples
    --------
    >>> import qcontrol as qc
    >>> from qcontrol.synth.saccade.timing import Oscillator
    >>> osc = Oscillator.of(qc.Plant.thesis())
    >>> round(osc.kappa, 4)  # ζ/√(1−ζ²) for ζ = 0.19
    0.1935
    >>> abs(osc.residual_vector([0.0, osc.time(3.14159265358979)], [1, 1])) > 0.5
    True
    """

    decay_rate: float
    damped_frequency: float

    @classmethod
    def of(cls, plant: Plant) -> Oscillator:
        """The oscillatory pole ``−σ + jωd`` of ``plant`` (from :meth:`Plant.modes`).

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.synth.saccade.timing import Oscillator
        >>> osc = Oscillator.of(qc.Plant.thesis(order=3))   # the complex pair of eq 41
        >>> round(osc.decay_rate, 3), round(osc.damped_frequency, 3)   # ζωn, ωn√(1−ζ²) at 11.4 Hz
        (13.609, 70.324)
        """
        _, mode = plant.oscillatory_mode()
        return cls(float(-mode.pole.real), float(mode.pole.imag))

    @property
    def kappa(self) -> float:
        """``κ = σ/ωd``: growth of a switch's vector per radian of damped phase."""
        return self.decay_rate / self.damped_frequency

    def angle(self, t: float | np.ndarray) -> float | np.ndarray:
        """Damped phase ``θ = ωd t`` (rad) of a time in seconds.

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.synth.saccade.timing import Oscillator
        >>> round(Oscillator.of(qc.Plant.thesis()).angle(0.01), 4)   # ωd · 10 ms, rad
        0.8883
        """
        return self.damped_frequency * t

    def time(self, theta: float | np.ndarray) -> float | np.ndarray:
        """Time in seconds of a damped phase ``θ`` (rad).

        Examples
        --------
        >>> import math, qcontrol as qc
        >>> from qcontrol.synth.saccade.timing import Oscillator
        >>> round(Oscillator.of(qc.Plant.thesis()).time(math.pi) * 1e3, 2)   # half a damped period, ms
        35.37
        """
        return theta / self.damped_frequency

    def phasor(self, theta: complex | np.ndarray) -> complex | np.ndarray:
        """``e^{(κ+j)θ}``: the vector of a unit switch at phase ``θ`` (eqs 62–63).

        Examples
        --------
        >>> import math, qcontrol as qc
        >>> from qcontrol.synth.saccade.timing import Oscillator
        >>> osc = Oscillator.of(qc.Plant.thesis())
        >>> z = osc.phasor(math.pi)
        >>> round(float(z.real), 4), round(math.exp(osc.kappa * math.pi), 4)   # −e^{κπ}: half a turn, grown
        (-1.8367, 1.8367)
        """
        return np.exp((self.kappa + 1j) * np.asarray(theta))

    def residual_vector(self, times, deltas) -> complex:
        """``R = Σ Aᵢ e^{(σ + jωd) tᵢ}`` (eqs 62–63 times ``e^{σ t_N}``); zero ⇔ no vibration.

        Examples
        --------
        >>> import qcontrol as qc
        >>> from qcontrol.synth.saccade.timing import Oscillator
        >>> p = qc.Plant.thesis()
        >>> osc = Oscillator.of(p)
        >>> zv = qc.saccade(p, 0, 4)                       # a zero-vibration design closes R
        >>> bool(abs(osc.residual_vector(zv.times, zv.deltas)) < 1e-12)
        True
        >>> round(abs(osc.residual_vector([0.0], [4])), 4)  # a step leaves R = 4
        4.0
        """
        t = np.asarray(times, dtype=float)
        a = np.asarray(deltas, dtype=float)
        return complex(np.sum(a * np.exp((self.decay_rate + 1j * self.damped_frequency) * t)))


@dataclass(frozen=True)
class ClosureBatch:
    """Many closure problems ``α + β e^{(κ+j)θ} + γ e^{(κ+j)T} = 0`` solved together.

    Attributes
    ----------
    alpha, beta, gamma : ndarray of complex, shape (P,)
        Constants of each problem (``beta`` and ``gamma`` nonzero).
    theta_min, theta_max : ndarray of float, shape (P,)
        Range searched for ``θ`` (rad).
    gap : ndarray of float, shape (P,)
        Required ``T − θ`` (rad).
    t_max : ndarray of float, shape (P,)
        Largest admissible ``T`` (rad).

    Examples
    --------
    >>> import numpy as np, qcontrol as qc
    >>> from qcontrol.synth.saccade.timing import ClosureBatch, Oscillator, closure_cells, refine
    >>> osc = Oscillator.of(qc.Plant.thesis())
    >>> pair = lambda a, b: np.array([a, b])
    >>> batch = ClosureBatch(pair(1 + 0j, 2 + 0j), pair(-1 + 0j, 1 + 0j), pair(1 + 0j, 1 + 0j),
    ...                      pair(1e-6, 1e-6), pair(6.0, 6.0), pair(1e-6, 1e-6), pair(6.0, 6.0))
    >>> batch.size                                      # patterns +1 -1 +1 and +2 +1 +1
    2
    >>> sorted({r.index for c in closure_cells(osc.kappa, batch) for r in refine(osc.kappa, batch, c)})
    [0, 1]
    """

    alpha: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    theta_min: np.ndarray
    theta_max: np.ndarray
    gap: np.ndarray
    t_max: np.ndarray

    @property
    def size(self) -> int:
        return int(self.alpha.size)


@dataclass(frozen=True)
class Root:
    """An admissible root of problem ``index`` of a batch: angles ``θ`` and ``T`` (rad).

    Examples
    --------
    >>> import numpy as np, qcontrol as qc
    >>> from qcontrol.synth.saccade.timing import ClosureBatch, Oscillator, closure_cells, refine
    >>> osc = Oscillator.of(qc.Plant.thesis())
    >>> one = lambda v: np.array([v])
    >>> batch = ClosureBatch(one(2 + 0j), one(1 + 0j), one(1 + 0j), one(1e-6), one(6.0),
    ...                      one(1e-6), one(6.0))      # pattern +2 +1 +1
    >>> (root,) = [r for c in closure_cells(osc.kappa, batch) for r in refine(osc.kappa, batch, c)]
    >>> root.index, round(float(osc.time(root.theta)) * 1e3, 2), round(float(osc.time(root.t)) * 1e3, 2)
    (0, 20.89, 43.36)
    """

    index: int
    theta: float
    t: float


@dataclass(frozen=True, order=True)
class Cell:
    """A grid cell ``[left, right]`` of problem ``index`` that may hold a root.

    ``lower`` is a lower estimate of ``T`` for a root in the cell (the sort key);
    ``tangent`` marks a local minimum of ``|Im q|`` (a possible root pair) rather than a
    sign change.

    Examples
    --------
    >>> import numpy as np, qcontrol as qc
    >>> from qcontrol.synth.saccade.timing import ClosureBatch, Oscillator, closure_cells
    >>> osc = Oscillator.of(qc.Plant.thesis())
    >>> one = lambda v: np.array([v])
    >>> batch = ClosureBatch(one(1 + 0j), one(-1 + 0j), one(1 + 0j), one(1e-6), one(6.0),
    ...                      one(1e-6), one(6.0))      # pattern +1 -1 +1
    >>> (cell,) = closure_cells(osc.kappa, batch)
    >>> cell.tangent, round(cell.left, 4), round(cell.right, 4), cell.lower <= 2.1105  # T of its root
    (False, 1.3926, 1.3988, True)
    """

    lower: float  # lower estimate of T for a root in the cell (sort key)
    index: int
    left: float
    right: float
    tangent: bool


def _phase(kappa: float, alpha, beta, gamma, theta):
    """``(Im q, Re q, T)`` of the closure phase condition at ``θ`` (arrays broadcast)."""
    return _phase_of(kappa, alpha, beta, gamma, np.exp((kappa + 1j) * theta))


def _phase_of(kappa: float, alpha, beta, gamma, z, *, modulus: bool = False):
    """Same as :func:`_phase` with ``z = e^{(κ+j)θ}`` given (and ``|w|`` if ``modulus``)."""
    w = -(alpha + beta * z)
    square = w.real**2 + w.imag**2
    with np.errstate(divide="ignore", invalid="ignore"):
        # modulus condition |γ| e^{κT} = |w|:  T = ln(|w|/|γ|)/κ
        t = (0.5 * np.log(square) - np.log(np.abs(gamma))) / kappa
        miss = np.angle(w) - np.angle(gamma) - t  # phase condition arg w − arg γ − T ≡ 0
    if modulus:
        return np.sin(miss), np.cos(miss), t, np.sqrt(square)
    return np.sin(miss), np.cos(miss), t


def _scan(kappa: float, batch: ClosureBatch, spacing: float, rows: np.ndarray) -> list[Cell]:
    """Candidate cells of ``rows``, which share one ``[θ_min, θ_max]`` range."""
    lo, hi = float(batch.theta_min[rows[0]]), float(batch.theta_max[rows[0]])
    n = max(int(math.ceil((hi - lo) / spacing)) + 1, 8)
    grid = np.linspace(lo, hi, n)
    return _scan_points(kappa, batch, rows, np.broadcast_to(grid, (rows.size, n)), 0)


def _scan_points(kappa: float, batch: ClosureBatch, rows: np.ndarray, theta: np.ndarray,
                 depth: int) -> list[Cell]:
    """Candidate cells between the points ``theta[r]`` (increasing) of each row ``rows[r]``.

    Each cell gets rigorous bounds on ``T``: ``|dw/dθ| ≤ L = |β| √(1+κ²) e^{κθ_right}`` on
    the cell, so ``|w|`` lies within ``(|w_a| + |w_b| ∓ L h)/2`` and ``T`` within the logs of
    those (``T = ln(|w|/|γ|)/κ``).  A cell whose ``T`` range misses ``[θ + gap, t_max]``
    cannot hold an admissible root and is dropped.  A cell whose phase miss
    ``arg w − arg γ − T`` may change by more than :data:`_STEEP` rad (``T`` is steep where
    ``κ`` is small: ``dT/dθ ∝ 1/κ``) is split into :data:`_SPLIT` parts and scanned again,
    so the sign-change scan cannot step over a root however lightly damped the mode is.
    """
    alpha, beta = batch.alpha[rows, None], batch.beta[rows, None]
    gamma = batch.gamma[rows, None]
    shared = theta.strides[0] == 0  # one grid for every row (the first level)
    line = theta[:1] if shared else theta
    growth = np.exp(kappa * line)
    im, re, t, size = _phase_of(kappa, alpha, beta, gamma, growth * np.exp(1j * line),
                                modulus=True)
    ok = np.isfinite(im) & (re > 0.3)  # a root has Re q = 1; Re q < 0 is the spurious branch
    tmax = batch.t_max[rows, None]
    need = batch.gap[rows, None]
    # |w| bounds in the cell from the Lipschitz constant of w(θ) = −(α + β e^{(κ+j)θ})
    lip = (np.abs(beta) * math.sqrt(1 + kappa**2)) * (growth[:, 1:] * np.diff(line, axis=1))
    total = size[:, :-1] + size[:, 1:]
    low2, high2 = total - lip, total + lip  # twice the bounds on |w| in the cell
    scale2 = 2 * np.abs(gamma)
    # T range meets [θ + gap, t_max]  <=>  low <= |γ| e^{κ t_max}, high >= |γ| e^{κ(θ+gap)}
    possible = (low2 <= scale2 * np.exp(kappa * tmax)) & (
        high2 >= (scale2 * np.exp(kappa * need)) * growth[:, :-1])
    # phase-miss change bound  ln(high/low)/κ + L h/low = log1p(u)/κ + u,  u = L h/low:
    # monotone in u, so the cell is steep iff u exceeds the root u* of log1p(u)/κ + u = STEEP
    if depth < _DEPTH:
        steep = possible & ((2 / _steep_ratio(kappa)) * lip > low2)
    else:
        steep = np.zeros_like(possible)  # resolution limit reached: scan the cells as they are

    def t_low(r: int, i: int) -> float:
        bound = 0.5 * low2[r, i]
        return (math.log(bound) - math.log(0.5 * scale2[r, 0])) / kappa if bound > 0 else -math.inf

    cells: list[Cell] = []
    # --- sign changes between neighbouring points
    pair_ok = ok[:, :-1] & ok[:, 1:]
    change = pair_ok & ((im[:, :-1] == 0) | (np.signbit(im[:, :-1]) != np.signbit(im[:, 1:])))
    for r, i in zip(*np.nonzero(change & possible & ~steep), strict=True):
        cells.append(Cell(t_low(r, i), int(rows[r]), float(theta[r, i]),
                          float(theta[r, i + 1]), False))
    # --- local minima of |Im q| that do not change sign: a root pair may hide in the cell
    a, b, c = im[:, :-2], im[:, 1:-1], im[:, 2:]
    same = (np.signbit(a) == np.signbit(b)) & (np.signbit(b) == np.signbit(c)) & (b != 0)
    valley = same & ok[:, :-2] & ok[:, 1:-1] & ok[:, 2:] & (np.abs(b) <= np.abs(a)) & \
        (np.abs(b) <= np.abs(c)) & ~steep[:, :-1] & ~steep[:, 1:]
    curvature = np.abs(a + c - 2 * b)
    with np.errstate(divide="ignore", invalid="ignore"):
        dip = np.abs(b) - (c - a) ** 2 / (8 * curvature)  # parabola minimum of |Im q|
    suspect = valley & (dip < 0.25 * np.abs(b) + 1e-12)
    for r, i in zip(*np.nonzero(suspect), strict=True):
        lower = min(t_low(r, i), t_low(r, i + 1))
        if lower <= tmax[r, 0]:
            cells.append(Cell(lower, int(rows[r]), float(theta[r, i]), float(theta[r, i + 2]),
                              True))
    # --- steep cells: split and scan again
    r_steep, i_steep = np.nonzero(steep)
    for start in range(0, r_steep.size, _CHUNK // (_SPLIT + 1)):
        rs, cs = r_steep[start:start + _CHUNK // (_SPLIT + 1)], i_steep[start:start +
                                                                       _CHUNK // (_SPLIT + 1)]
        left, right = theta[rs, cs], theta[rs, cs + 1]
        parts = left[:, None] + (right - left)[:, None] * _PARTS[None, :]
        parts[:, -1] = right
        cells.extend(_scan_points(kappa, batch, rows[rs], parts, depth + 1))
    return cells


@functools.lru_cache(maxsize=64)
def _steep_ratio(kappa: float) -> float:
    """``u*`` with ``log1p(u*)/κ + u* = _STEEP`` (the largest safe ``L h/|w|`` of a cell)."""
    return float(brentq(lambda u: math.log1p(u) / kappa + u - _STEEP, 0.0, _STEEP))


def _cells(kappa: float, batch: ClosureBatch, spacing: float) -> list[Cell]:
    if batch.size == 0:
        return []
    valid = np.flatnonzero(batch.theta_max > batch.theta_min)
    cells: list[Cell] = []
    ranges = np.stack((batch.theta_min[valid], batch.theta_max[valid]), axis=1)
    keys, group = np.unique(ranges, axis=0, return_inverse=True)
    for g, (lo, hi) in enumerate(keys):
        rows = valid[group.reshape(-1) == g]
        step = max(_CHUNK // (int((hi - lo) / spacing) + 2), 1)
        for start in range(0, rows.size, step):
            cells.extend(_scan(kappa, batch, spacing, rows[start:start + step]))
    cells.sort()
    return cells


def _refine(kappa: float, batch: ClosureBatch, cell: Cell) -> list[Root]:
    i = cell.index
    alpha, beta, gamma = complex(batch.alpha[i]), complex(batch.beta[i]), complex(batch.gamma[i])

    def f(x: float) -> float:
        return float(_phase(kappa, alpha, beta, gamma, x)[0])

    brackets: list[tuple[float, float]] = []
    if cell.tangent:
        sign = math.copysign(1.0, f(0.5 * (cell.left + cell.right)))
        best = minimize_scalar(lambda x: sign * f(x), bounds=(cell.left, cell.right),
                               method="bounded", options={"xatol": 1e-13})
        if sign * f(best.x) < 0:
            brackets = [(cell.left, float(best.x)), (float(best.x), cell.right)]
    else:
        brackets = [(cell.left, cell.right)]
    roots = []
    for left, right in brackets:
        fl, fr = f(left), f(right)
        if fl * fr > 0:
            # a root on a grid point: the vectorised scan saw a sign change that the scalar
            # evaluation rounds away (|f| ~ 1e-16 at the endpoint); keep that endpoint
            if min(abs(fl), abs(fr)) > _ENDPOINT_ZERO:
                continue
            theta = left if abs(fl) < abs(fr) else right
        else:
            theta = left if fl == 0 else right if fr == 0 else brentq(f, left, right, xtol=_XTOL)
        im, re, t = _phase(kappa, alpha, beta, gamma, theta)
        t = float(t)
        if not (math.isfinite(t) and re > 0):
            continue
        ez = cmath.exp((kappa + 1j) * theta)
        et = cmath.exp((kappa + 1j) * t)
        scale = abs(alpha) + abs(beta * ez) + abs(gamma * et)
        if abs(alpha + beta * ez + gamma * et) > _ACCEPT * scale:
            continue
        if theta < batch.theta_min[i] or t < theta + batch.gap[i] or t > batch.t_max[i]:
            continue
        roots.append(Root(i, float(theta), t))
    return roots


def closure_cells(kappa: float, batch: ClosureBatch, *,
                  spacing: float = 2 * math.pi / 1024) -> list[Cell]:
    """Grid cells of ``batch`` that may hold a root, sorted by a lower estimate of ``T``.

    A cell is either a sign change of the phase condition between two grid points, or a
    local minimum of ``|Im q|`` whose parabola dips below zero (two roots in one cell).
    Refine a cell with :func:`refine`; a caller that wants the earliest admissible root
    refines cells in order and stops once ``cell.lower`` exceeds its best ``T``.

    Examples
    --------
    >>> import numpy as np, qcontrol as qc
    >>> from qcontrol.synth.saccade.timing import ClosureBatch, Oscillator, closure_cells
    >>> osc = Oscillator.of(qc.Plant.thesis())
    >>> one = lambda v: np.array([v])
    >>> batch = ClosureBatch(one(1 + 0j), one(-1 + 0j), one(1 + 0j), one(1e-6), one(6.0),
    ...                      one(1e-6), one(6.0))     # pattern +1 -1 +1
    >>> len(closure_cells(osc.kappa, batch)) >= 1
    True
    """
    if not kappa > 0:
        raise ValueError(f"{kappa=} must be > 0 (a damped oscillator)")
    if not spacing > 0:
        raise ValueError(f"{spacing=} must be > 0 rad")
    return _cells(kappa, batch, spacing)


def refine(kappa: float, batch: ClosureBatch, cell: Cell) -> list[Root]:
    """Admissible roots inside one cell (brentq on the phase condition, then checks).

    A root is kept only if the closure error is below ``1e-9`` of the vectors' size and
    ``θ ≥ θ_min``, ``T ≥ θ + gap``, ``T ≤ t_max`` hold.

    Examples
    --------
    >>> import numpy as np, qcontrol as qc
    >>> from qcontrol.synth.saccade.timing import (ClosureBatch, Oscillator, closure_cells,
    ...                                             refine)
    >>> osc = Oscillator.of(qc.Plant.thesis())
    >>> one = lambda v: np.array([v])
    >>> batch = ClosureBatch(one(1 + 0j), one(-1 + 0j), one(1 + 0j), one(1e-6), one(6.0),
    ...                      one(1e-6), one(6.0))     # pattern +1 -1 +1 (UM-ZV)
    >>> roots = [r for c in closure_cells(osc.kappa, batch) for r in refine(osc.kappa, batch, c)]
    >>> root = min(roots, key=lambda r: r.t)
    >>> r = 1 - osc.phasor(root.theta) + osc.phasor(root.t)
    >>> bool(abs(r) < 1e-12), round(float(osc.time(root.t)) * 1e3, 2)  # ms
    (True, 23.76)
    """
    return _refine(kappa, batch, cell)
