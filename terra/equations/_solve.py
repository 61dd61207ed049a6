"""Vectorised root finding for monotonic equations: the model's load equations and the
cone-index models' mobility limits."""

import numpy as np

#: Relative load residual |W(θ)/W − 1| accepted as converged (docs/model.md asks ≤ 1e-10).
RESIDUAL_TOLERANCE = 1e-12
MAX_ITERATIONS = 100
#: Steps of :func:`geometric_bracket`: 2100 factors of 2 span every positive double.
MAX_BRACKET_STEPS = 2100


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


def geometric_bracket(fun, x0, args=(), factor=2.0, maxiter=MAX_BRACKET_STEPS):
    """``[lo, hi]`` with ``fun(lo) <= 0 <= fun(hi)`` for every element at once, on x > 0.

    ``fun`` is as for :func:`increasing_root` (only its ``f`` is used), increasing on
    x > 0. Each element steps from ``x0`` by ``factor``, up while ``f < 0`` and down while
    ``f > 0``; its bracket is the last two points, so it depends on that element alone.
    NaN where ``f`` is NaN or no sign change is met within ``maxiter`` steps.

    Returns ``(lo, hi)`` as 1-D arrays.
    """
    arrays = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (x0, *args)))
    x = np.array(arrays[0]).ravel()
    args = [a.ravel() for a in arrays[1:]]
    lo, hi = np.full(x.shape, np.nan), np.full(x.shape, np.nan)
    index = np.arange(x.size)
    with np.errstate(over="ignore", under="ignore"):
        f = fun(x, *args)[0]
        grow = f < 0
        for _ in range(maxiter):
            below, above = f <= 0, f >= 0
            lo[index[below]], hi[index[above]] = x[below], x[above]
            keep = ~((grow & above) | (~grow & below) | np.isnan(f))
            index, x, grow = index[keep], x[keep], grow[keep]
            args = [a[keep] for a in args]
            if not index.size:
                break
            x = np.where(grow, x * factor, x / factor)
            f = fun(x, *args)[0]
    lo[index], hi[index] = np.nan, np.nan
    return lo, hi
