"""The Fig. 20 line: q on the cone index, fitted by least squares to Table 2's soils.

Eq. 31 (q = 0.7 CI − 0.6 kgf/cm²) is the paper's line through these points; the fit's
scatter is what :mod:`terra.uncertainty` draws q from where q comes from the cone index.

>>> fit = line_fit([1.0, 2.0, 3.0, 4.0], [0.1, 0.8, 1.4, 2.3])
>>> round(fit.slope, 3), round(fit.intercept, 3), round(fit.slope_stderr, 4), fit.n
(0.72, -0.65, 0.0424, 4)
"""

from dataclasses import dataclass

import numpy as np
import pandas as pd

from .equations.cone_index import PAPER_INTERCEPT_KGF_CM2, PAPER_SLOPE
from .io import paper


@dataclass(frozen=True)
class LineFit:
    """An ordinary least-squares line y = slope·x + intercept, with its standard errors."""

    slope: float
    intercept: float            #: [kgf/cm²] for Fig. 20
    slope_stderr: float
    intercept_stderr: float
    r: float                    #: Pearson correlation
    n: int
    residuals: pd.DataFrame     #: per point: x, y, fitted, residual (y − fitted)

    def prediction_stderr(self, x):
        r"""Standard error of a new point's y about the line at ``x``.

        .. math:: s\sqrt{1 + 1/n + (x - \bar x)^2 / S_{xx}}, \quad
                  s^2 = \sum e^2 / (n - 2)

        NaN for n < 3.
        """
        res = self.residuals
        if self.n < 3:
            return np.full(np.shape(x), np.nan)
        s = np.sqrt((res["residual"] ** 2).sum() / (self.n - 2))
        xs = res.iloc[:, 0].to_numpy(float)
        sxx = ((xs - xs.mean()) ** 2).sum()
        return s * np.sqrt(1 + 1 / self.n + (np.asarray(x, dtype=float) - xs.mean()) ** 2 / sxx)

    def table(self):
        """Coefficients with standard errors, beside the paper's eq. (31)."""
        return pd.DataFrame(
            {"terra fit": [self.slope, self.intercept],
             "standard error": [self.slope_stderr, self.intercept_stderr],
             "paper, eq. (31)": [PAPER_SLOPE, PAPER_INTERCEPT_KGF_CM2]},
            index=pd.Index(["slope [-]", "intercept [kgf/cm**2]"], name="coefficient"))


def line_fit(x, y, labels=None):
    """OLS fit of y on x (:func:`scipy.stats.linregress`); NaN errors if n < 3."""
    from scipy import stats as sps      # lazy: scipy.stats is off terra predict's path

    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.size < 2 or np.ptp(x) == 0:
        raise ValueError(f"a line needs at least 2 points with different x; got {x.size}")
    fit = sps.linregress(x, y)
    fitted = fit.slope * x + fit.intercept
    se = (fit.stderr, fit.intercept_stderr) if x.size > 2 else (np.nan, np.nan)
    residuals = pd.DataFrame({"x": x, "y": y, "fitted": fitted, "residual": y - fitted},
                             index=pd.Index(labels if labels is not None else range(x.size)))
    return LineFit(float(fit.slope), float(fit.intercept), float(se[0]), float(se[1]),
                   float(fit.rvalue), int(x.size), residuals)


def fig20_fit():
    """Fig. 20: q on CI for the eight soils of Table 2, by least squares [kgf/cm²].

    The residuals frame has columns ``cone_index``, ``q``, ``fitted``, ``residual``,
    ``paper_line`` (0.7 CI − 0.6) and ``paper_residual``, indexed by soil id.
    """
    t = paper.table2()
    fit = line_fit(t["cone_index"], t["q"], labels=t.index)
    res = fit.residuals.rename(columns={"x": "cone_index", "y": "q"})
    res["paper_line"] = PAPER_SLOPE * res["cone_index"] + PAPER_INTERCEPT_KGF_CM2
    res["paper_residual"] = res["q"] - res["paper_line"]
    res.index.name = "soil"
    return LineFit(fit.slope, fit.intercept, fit.slope_stderr, fit.intercept_stderr,
                   fit.r, fit.n, res)
