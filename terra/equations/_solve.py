"""Vectorised root finding for the model's monotonic load equations."""

import numpy as np

#: Relative load residual |W(θ)/W − 1| accepted as converged (docs/model.md asks ≤ 1e-10).
RESIDUAL_TOLERANCE = 1e-12
MAX_ITERATIONS = 100


def increasing_root(fun, lo, hi, x0, args=(), tol=RESIDUAL_TOLERANCE, maxiter=MAX_ITERATIONS):
    """Root of ``fun`` on ``[lo, hi]`` for every element at once.

    ``fun(x, *args)`` returns ``(f, dfdx)`` for a function that increases on the
    bracket with ``f(lo) <= 0 <= f(hi)``. Newton steps are taken where they stay inside
    the shrinking bracket and bisection elsewhere, so every element converges, the
    answer never leaves ``[lo, hi]``, and the loop ends after ``maxiter`` iterations.
    Elements that are done drop out of the work arrays.

    Returns ``(x, residual)`` as 1-D arrays.
    """
    arrays = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (lo, hi, x0, *args)))
    lo, hi, x = (np.array(a).ravel() for a in arrays[:3])
    args = [a.ravel() for a in arrays[3:]]
    x = np.clip(x, lo, hi)
    out = x.copy()
    residual = np.full(x.shape, np.inf)
    index = np.arange(x.size)
    for _ in range(maxiter):
        f, df = fun(x, *args)
        done = np.abs(f) <= tol
        out[index] = x
        residual[index] = np.abs(f)
        hi = np.where(f > 0, x, hi)
        lo = np.where(f < 0, x, lo)
        done |= (hi - lo) <= 4 * np.finfo(float).eps * np.maximum(np.abs(hi), 1e-300)
        if done.all():
            break
        with np.errstate(divide="ignore", invalid="ignore"):
            step = x - f / df
        inside = (step > lo) & (step < hi)
        # Done elements stay put, so each answer is independent of what it is batched with.
        x = np.where(done, x, np.where(inside, step, 0.5 * (lo + hi)))
        # Compacting costs a copy of every argument: only worth it once many are done.
        if done.sum() > 0.2 * done.size:
            keep = ~done
            index, x, lo, hi = index[keep], x[keep], lo[keep], hi[keep]
            args = [a[keep] for a in args]
    return out, residual
