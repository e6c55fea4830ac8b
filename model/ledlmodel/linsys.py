"""A named linear system, its exact discretisation, and a fast fixed-step run.

The flight model is one linear time-invariant system ``x' = A x + B u`` assembled from
blocks (rigid body, control lags, structural-mode filters, gust filters). Blocks refer to
states and inputs by name; a ``Sig`` is a linear combination of names. Everything is numpy
only (no scipy at run time): ``expm`` is scaling-and-squaring with a Taylor series.
"""

import numpy as np


class Sig(dict):
    """A linear combination of state/input names: {name: coefficient}."""

    def __add__(self, other):
        out = Sig(self)
        for k, v in other.items():
            out[k] = out.get(k, 0.0) + v
        return out

    def __mul__(self, k):
        return Sig({n: c * k for n, c in self.items()})

    __rmul__ = __mul__

    def __neg__(self):
        return self * -1.0

    def __sub__(self, other):
        return self + (-other)


def sig(name, coef=1.0):
    return Sig({name: coef})


ZERO = Sig()


class LinSys:
    """States and inputs by name; ``add(target, signal, k)`` adds k*signal to target'."""

    def __init__(self):
        self.states = []
        self.inputs = []
        self._eq = {}

    def state(self, *names):
        for n in names:
            if n in self._eq or n in self.inputs:
                raise ValueError(f"duplicate name {n}")
            self.states.append(n)
            self._eq[n] = Sig()

    def input(self, *names):
        for n in names:
            if n in self._eq or n in self.inputs:
                raise ValueError(f"duplicate name {n}")
            self.inputs.append(n)

    def add(self, target, signal, k=1.0):
        if isinstance(signal, str):
            signal = sig(signal)
        self._eq[target] = self._eq[target] + signal * k

    def deriv(self, name):
        """The right-hand side of name' as a Sig (so far)."""
        return Sig(self._eq[name])

    def matrices(self):
        si = {n: i for i, n in enumerate(self.states)}
        ui = {n: i for i, n in enumerate(self.inputs)}
        A = np.zeros((len(si), len(si)))
        B = np.zeros((len(si), len(ui)))
        for t, eq in self._eq.items():
            for n, c in eq.items():
                if n in si:
                    A[si[t], si[n]] += c
                elif n in ui:
                    B[si[t], ui[n]] += c
                else:
                    raise KeyError(f"{t}' refers to unknown name {n}")
        return A, B

    def rows(self, s):
        """A Sig as (state row, input row) for evaluating it on X, U."""
        cx = np.zeros(len(self.states))
        cu = np.zeros(len(self.inputs))
        for n, c in s.items():
            if n in self._eq:
                cx[self.states.index(n)] += c
            else:
                cu[self.inputs.index(n)] += c
        return cx, cu


def expm(M):
    """Matrix exponential, scaling and squaring with an 18-term Taylor series."""
    norm = np.abs(M).sum(axis=1).max()
    s = max(0, int(np.ceil(np.log2(norm / 0.25))) if norm > 0 else 0)
    Ms = M / 2.0 ** s
    E = np.eye(len(M))
    term = np.eye(len(M))
    for k in range(1, 19):
        term = term @ Ms / k
        E = E + term
    for _ in range(s):
        E = E @ E
    return E


def discretize(A, B, dt):
    """Zero-order-hold discretisation: exact for inputs held over each step."""
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A * dt
    M[:n, n:] = B * dt
    E = expm(M)
    return E[:n, :n], E[:n, n:]


def run_loop(Ad, Bd, x0, U):
    """Reference stepper: x[k+1] = Ad x[k] + Bd u[k]; returns (X, x[N]), X[k] = x[k]."""
    X = np.empty((len(U), len(x0)))
    x = np.array(x0, dtype=float)
    for k, u in enumerate(U):
        X[k] = x
        x = Ad @ x + Bd @ u
    return X, x


class Stepper:
    """The same recursion, L ticks at a time ("lifted"), for speed.

    Within a block of L ticks starting at state x_b,
        x[b L + i] = M^i x_b + sum_{j < i} M^(i-1-j) Bd u[b L + j],
    so all blocks' forced parts are one matrix product of the inputs with a block-
    Toeplitz matrix, and only the L-th state of each block is carried in a Python loop.
    Several state matrices may be given (feedback loops closed over parts of a run);
    ``which`` picks one per block. Exact to rounding (checked against ``run_loop``).
    """

    def __init__(self, mats, Bd, L=20):
        self.L, self.Bd = L, Bd
        self._lift = [self._lifted(M) for M in mats]

    def _lifted(self, M):
        n, m = self.Bd.shape
        L = self.L
        P = np.empty((L + 1, n, n))
        P[0] = np.eye(n)
        for i in range(1, L + 1):
            P[i] = M @ P[i - 1]
        PB = P[:L] @ self.Bd                       # M^k Bd, k = 0..L-1
        T = np.zeros((L * m, L * n))
        for i in range(1, L):
            for j in range(i):
                T[j * m:(j + 1) * m, i * n:(i + 1) * n] = PB[i - 1 - j].T
        E = np.concatenate([PB[L - 1 - j].T for j in range(L)])   # (L m, n)
        n = M.shape[0]
        H = P[:L].transpose(2, 0, 1).reshape(n, L * n)   # starts @ H: all M^i x_b
        return H, P[L].T.copy(), T, E

    def run(self, x0, U, which=None):
        """U: (N, m) with N a multiple of L; which: (N / L,) matrix index per block."""
        L = self.L
        N, m = U.shape
        nb = N // L
        if nb * L != N:
            raise ValueError("run length must be a multiple of the block length")
        which = np.zeros(nb, np.intp) if which is None else np.asarray(which, np.intp)
        Ub = U.reshape(nb, L * m)
        n = self.Bd.shape[0]
        forced = np.empty((nb, L * n))
        ends = np.empty((nb, n))
        for w in np.unique(which):
            sel = which == w
            _, _, T, E = self._lift[w]
            forced[sel] = Ub[sel] @ T
            ends[sel] = Ub[sel] @ E
        starts = np.empty((nb, n))
        x = np.array(x0, dtype=float)
        for b, w in enumerate(which.tolist()):
            starts[b] = x
            x = x @ self._lift[w][1] + ends[b]
        for w in np.unique(which):
            sel = which == w
            forced[sel] += starts[sel] @ self._lift[w][0]
        return forced.reshape(N, n), x
