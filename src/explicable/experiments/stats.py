"""Statistics of the experiments: means, standard deviations and two-sided t-tests.

Every comparison in spec section 7 is a two-sided t-test from :mod:`scipy.stats`: paired
(:func:`scipy.stats.ttest_rel`) where the two samples pair up (the same problem solved by
two planners, the same public goal under two selectors), otherwise Welch's independent test
(:func:`scipy.stats.ttest_ind` with ``equal_var=False``).

Degenerate samples get a defined answer instead of scipy's ``nan``:

* fewer than two pairs (or fewer than two values on a side): ``p = None`` (no test);
* identical samples (every difference zero, or both sides constant and equal): ``p = 1.0``;
* a constant non-zero difference: scipy's answer, ``p = 0.0`` (``t = ±inf``).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats as _st

#: differences smaller than this count as zero (floating noise of means of shares)
_EPS = 1e-12


def mean(values: Sequence[float]) -> float | None:
    """The arithmetic mean; None for an empty sample."""
    if len(values) == 0:
        return None
    return float(np.mean(np.asarray(values, dtype=float)))


def std(values: Sequence[float]) -> float | None:
    """The sample standard deviation (``ddof = 1``); 0.0 for one value, None for none."""
    if len(values) == 0:
        return None
    if len(values) == 1:
        return 0.0
    return float(np.std(np.asarray(values, dtype=float), ddof=1))


@dataclass(frozen=True)
class TTest:
    """A two-sided t-test of ``a`` against ``b``.

    ``statistic`` is positive when ``a``'s mean is larger; it and ``p`` are None when no
    test is possible (too few values); ``statistic`` is None also when it is infinite.
    """

    p: float | None
    statistic: float | None
    n: int
    paired: bool
    mean_a: float | None
    mean_b: float | None


def _finite(x: float) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def paired_t(a: Sequence[float], b: Sequence[float]) -> TTest:
    """Two-sided paired t-test (``scipy.stats.ttest_rel``) of ``a`` vs ``b``."""
    if len(a) != len(b):
        raise ValueError(f"paired samples differ in size: {len(a)} vs {len(b)}")
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    n = len(x)
    ma, mb = mean(x), mean(y)
    if n < 2:
        return TTest(None, None, n, True, ma, mb)
    d = x - y
    if np.all(np.abs(d) <= _EPS):
        return TTest(1.0, 0.0, n, True, ma, mb)
    if np.all(np.abs(d - d[0]) <= _EPS):  # constant non-zero difference: zero variance
        return TTest(0.0, None, n, True, ma, mb)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = _st.ttest_rel(x, y)
    return TTest(float(res.pvalue), _finite(res.statistic), n, True, ma, mb)


def independent_t(a: Sequence[float], b: Sequence[float]) -> TTest:
    """Two-sided Welch t-test (``scipy.stats.ttest_ind``, ``equal_var=False``)."""
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    ma, mb = mean(x), mean(y)
    n = len(x) + len(y)
    if len(x) < 2 or len(y) < 2:
        return TTest(None, None, n, False, ma, mb)
    if np.ptp(x) <= _EPS and np.ptp(y) <= _EPS:
        same = abs(float(x[0]) - float(y[0])) <= _EPS
        return TTest(1.0 if same else 0.0, 0.0 if same else None, n, False, ma, mb)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = _st.ttest_ind(x, y, equal_var=False)
    return TTest(float(res.pvalue), _finite(res.statistic), n, False, ma, mb)


def stars(p: float | None) -> str:
    """Significance marks for the report: ``***`` p < 0.001, ``**`` < 0.01, ``*`` < 0.05."""
    if p is None:
        return ""
    if p < 0.001:
        return "***"
    if p < 0.01:
        return "**"
    if p < 0.05:
        return "*"
    return ""
