"""The MPC quadratic program, condensed once and re-solved by Clarabel with new data.

Over a horizon of ``N`` samples of the ZOH model ``x_{j+1} = Φ x_j + Γ u_j`` the
predicted states are ``X = F x_0 + G U`` (condensed), and the cost

    ``Σ_{j=1}^{N−1} (x_j − x_ref,j)ᵀ Q (x_j − x_ref,j) + (x_N − x_ref,N)ᵀ S (x_N − x_ref,N)
    + Σ_{j=0}^{N−1} R (u_j − u_ref,j)²``,  ``lo ≤ u_j ≤ hi``

(``Q = w CᵀC`` on the level error, ``S`` the Riccati solution of the same weights:
without active bounds the first move equals PWM-LQR's feedback) is the QP
``min ½ Uᵀ H U + qᵀ U`` with a fixed Hessian and box, and only
``q = 2 [Gᵀ Q̄ (F x_0 − X_ref) − R̄ U_ref]`` changing from sample to sample.  The
Clarabel solver is built once (``presolve_enable = False`` so its data may be updated)
and each sample calls ``solver.update(q=…)`` then ``solve()``: no re-canonicalisation.
Clarabel is an interior-point method; it does not warm-start from the previous
iterate — the saving is the skipped set-up (equilibration, symbolic factorisation).

:meth:`MpcProblem.cvxpy_problem` states the same problem in state form as a
``cp.Parameter``-ised cvxpy problem (built once, re-solved with new parameter values):
the peer of the benchmark and an independent formulation for the tests.
"""

from __future__ import annotations

import numpy as np
from scipy import sparse

__all__ = ["MpcProblem"]


def _root(weight: np.ndarray) -> np.ndarray:
    """``L`` with ``Lᵀ L = W`` for a symmetric PSD ``W`` (eigen-decomposition)."""
    values, vectors = np.linalg.eigh((weight + weight.T) / 2.0)
    return np.sqrt(np.clip(values, 0.0, None))[:, None] * vectors.T


class MpcProblem:
    """A condensed box-constrained MPC QP on a ZOH model, solved by Clarabel directly.

    Parameters
    ----------
    phi, gamma : ndarray
        ZOH model ``x_{j+1} = Φ x_j + Γ u_j`` (``(n, n)``, ``(n,)``).
    q_state, terminal : ndarray
        Stage weight ``Q`` and terminal weight ``S`` (``(n, n)``).
    weight_input : float
        ``R``.
    horizon : int
        ``N``.
    bounds : (float, float)
        Input bounds ``(lo, hi)``.

    Examples
    --------
    >>> import numpy as np
    >>> from qcontrol.synth.mpc import MpcProblem
    >>> qp = MpcProblem(np.eye(1), np.ones(1), np.eye(1), np.eye(1), 1.0, 3, (0.0, 1.0))
    >>> u, status = qp.solve(np.zeros(1), np.full((3, 1), 5.0), np.zeros(3))
    >>> status, float(u[0].round(6))   # wants to go far up: the bound holds it at 1
    ('Solved', 1.0)
    """

    def __init__(self, phi: np.ndarray, gamma: np.ndarray, q_state: np.ndarray,
                 terminal: np.ndarray, weight_input: float, horizon: int,
                 bounds: tuple[float, float]) -> None:
        import clarabel

        n = phi.shape[0]
        self.n, self.horizon, self.bounds = n, int(horizon), (float(bounds[0]), float(bounds[1]))
        self.phi, self.gamma = np.asarray(phi, float), np.asarray(gamma, float).reshape(-1)
        self.q_state, self.terminal = np.asarray(q_state, float), np.asarray(terminal, float)
        self.weight_input = float(weight_input)
        N = self.horizon
        powers = [np.eye(n)]
        for _ in range(N):
            powers.append(self.phi @ powers[-1])
        self.free = np.vstack(powers[1:])                      # F: (N n, n)
        forced = np.zeros((N * n, N))                          # G: (N n, N)
        for j in range(N):
            for i in range(j + 1):
                forced[j * n:(j + 1) * n, i] = powers[j - i] @ self.gamma
        self.forced = forced
        weights = np.zeros((N * n, N * n))                     # Q̄ = diag(Q, …, Q, S)
        for j in range(N):
            weights[j * n:(j + 1) * n, j * n:(j + 1) * n] = terminal if j == N - 1 else q_state
        self.weights = weights
        self._gq = forced.T @ weights                          # Gᵀ Q̄
        self.hessian = 2.0 * (self._gq @ forced + self.weight_input * np.eye(N))
        # the solver sees the cost divided by the Hessian's largest diagonal entry (same
        # minimiser, objective of order one for its absolute and relative tolerances)
        self._scale = 1.0 / float(np.max(np.diag(self.hessian)))
        lo, hi = self.bounds
        box = sparse.vstack([sparse.identity(N), -sparse.identity(N)]).tocsc()
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        settings.presolve_enable = False        # data updates need the problem as given
        settings.input_sparse_dropzeros = False
        settings.max_threads = 1                # deterministic and no thread start-up per solve
        settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = 1e-10
        self._solver = clarabel.DefaultSolver(
            sparse.triu(sparse.csc_matrix(self.hessian * self._scale)).tocsc(), np.zeros(N), box,
            np.concatenate([np.full(N, hi), np.full(N, -lo)]),
            [clarabel.NonnegativeConeT(2 * N)], settings)

    def linear_term(self, x0: np.ndarray, x_ref: np.ndarray, u_ref: np.ndarray) -> np.ndarray:
        """``q`` for the current state and references (``x_ref``: ``(N, n)``, ``u_ref``: ``(N,)``).

        Examples
        --------
        >>> import numpy as np
        >>> from qcontrol.synth.mpc import MpcProblem
        >>> qp = MpcProblem(np.eye(1), np.ones(1), np.eye(1), np.eye(1), 1.0, 2, (0.0, 1.0))
        >>> qp.linear_term(np.zeros(1), np.zeros((2, 1)), np.zeros(2)).tolist()
        [0.0, 0.0]
        """
        prediction = self.free @ np.asarray(x0, float) - np.asarray(x_ref, float).reshape(-1)
        return 2.0 * (self._gq @ prediction - self.weight_input * np.asarray(u_ref, float))

    def solve(self, x0: np.ndarray, x_ref: np.ndarray, u_ref: np.ndarray) -> tuple[np.ndarray, str]:
        """Optimal input sequence ``U`` and Clarabel's status (updates ``q`` only).

        Examples
        --------
        >>> import numpy as np
        >>> from qcontrol.synth.mpc import MpcProblem
        >>> qp = MpcProblem(np.eye(1), np.ones(1), np.eye(1), np.eye(1), 1.0, 2, (-9.0, 9.0))
        >>> u, status = qp.solve(np.zeros(1), np.ones((2, 1)), np.zeros(2))
        >>> status, u.round(4).tolist()   # unconstrained optimum of the small QP
        ('Solved', [0.6, 0.2])
        """
        self._solver.update(q=self._scale * self.linear_term(x0, x_ref, u_ref))
        solution = self._solver.solve()
        return np.asarray(solution.x, dtype=float), str(solution.status)

    def cvxpy_problem(self):
        """The same problem in state form as a Parameter-ised cvxpy problem.

        Returns ``(problem, u, parameters)`` with ``parameters = (x0, x_ref, u_ref)``;
        set their ``.value`` and call ``problem.solve(solver=cp.CLARABEL)``.

        Examples
        --------
        >>> import numpy as np, cvxpy as cp
        >>> from qcontrol.synth.mpc import MpcProblem
        >>> qp = MpcProblem(np.eye(1), np.ones(1), np.eye(1), np.eye(1), 1.0, 2, (-9.0, 9.0))
        >>> problem, u, (x0, x_ref, u_ref) = qp.cvxpy_problem()
        >>> x0.value, x_ref.value, u_ref.value = np.zeros(1), np.ones((2, 1)), np.zeros(2)
        >>> _ = problem.solve(solver=cp.CLARABEL)
        >>> u.value.round(4).tolist()
        [0.6, 0.2]
        """
        import cvxpy as cp

        n, N = self.n, self.horizon
        x0 = cp.Parameter(n)
        x_ref = cp.Parameter((N, n))
        u_ref = cp.Parameter(N)
        x = cp.Variable((N + 1, n))
        u = cp.Variable(N)
        lo, hi = self.bounds
        constraints = [x[0] == x0, u >= lo, u <= hi]
        constraints += [x[j + 1] == self.phi @ x[j] + self.gamma * u[j] for j in range(N)]
        root_q, root_s = _root(self.q_state), _root(self.terminal)  # ‖L z‖² = zᵀ W z (DPP form)
        stage = sum(cp.sum_squares(root_q @ (x[j] - x_ref[j - 1])) for j in range(1, N))
        cost = (stage + cp.sum_squares(root_s @ (x[N] - x_ref[N - 1]))
                + self.weight_input * cp.sum_squares(u - u_ref))
        return cp.Problem(cp.Minimize(cost), constraints), u, (x0, x_ref, u_ref)
