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


def run(Ad, Bd, x0, U, Ad_alt=None, use_alt=None):
    """x[k+1] = Ad x[k] + Bd u[k]; returns (X with X[k] = x[k], x[N]).

    With Ad_alt and a boolean array use_alt, ticks where use_alt is true step with
    Ad_alt instead (a feedback loop closed over part of the run).
    """
    Bu = U @ Bd.T
    N = len(U)
    X = np.empty((N, len(x0)))
    x = np.array(x0, dtype=float)
    mats = [np.ascontiguousarray(Ad.T)]
    which = np.zeros(N, dtype=np.intp)
    if Ad_alt is not None:
        mats.append(np.ascontiguousarray(Ad_alt.T))
        which[np.asarray(use_alt, dtype=bool)] = 1
    for k, w in enumerate(which.tolist()):
        X[k] = x
        x = x @ mats[w] + Bu[k]
    return X, x
