"""Agreement statistics of the labelling study (numpy).

* :func:`fleiss_kappa` — Fleiss' kappa of categorical ratings. Items may have different
  numbers of raters (at least 2 each): per item ``P_i = (Σ_j n_ij² − n_i) / (n_i (n_i − 1))``,
  ``p_j = Σ_i n_ij / Σ_i n_i``, ``κ = (P̄ − P_e) / (1 − P_e)`` with ``P̄`` the mean of ``P_i``
  and ``P_e = Σ_j p_j²``; with the same number of raters per item this is Fleiss (1971).
* :func:`cronbach_alpha` — Cronbach's alpha of ``k`` items over observations:
  ``α = k / (k − 1) · (1 − Σ var(item) / var(Σ items))`` (sample variances).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def fleiss_kappa(counts: Sequence[Sequence[float]] | np.ndarray) -> float | None:
    """Fleiss' kappa from an ``items × categories`` matrix of rating counts.

    Items with fewer than 2 ratings are left out. None when no item is left or when the
    expected agreement is 1 (every rating in one category: kappa is undefined)."""
    m = np.asarray(counts, dtype=float)
    if m.ndim != 2:
        raise ValueError("counts must be a 2-d matrix (items x categories)")
    n_i = m.sum(axis=1)
    m, n_i = m[n_i >= 2], n_i[n_i >= 2]
    if len(m) == 0:
        return None
    p_i = ((m ** 2).sum(axis=1) - n_i) / (n_i * (n_i - 1))
    p_j = m.sum(axis=0) / n_i.sum()
    p_e = float((p_j ** 2).sum())
    if np.isclose(p_e, 1.0):
        return None
    return float((p_i.mean() - p_e) / (1 - p_e))


def cronbach_alpha(items: Sequence[Sequence[float]] | np.ndarray) -> float | None:
    """Cronbach's alpha from an ``observations × items`` matrix (``k ≥ 2`` items).

    None with fewer than 2 observations or when the total has no variance."""
    x = np.asarray(items, dtype=float)
    if x.ndim != 2 or x.shape[1] < 2:
        raise ValueError("items must be a 2-d matrix with at least 2 columns")
    if x.shape[0] < 2:
        return None
    k = x.shape[1]
    total = x.sum(axis=1).var(ddof=1)
    if np.isclose(total, 0.0):
        return None
    return float(k / (k - 1) * (1 - x.var(axis=0, ddof=1).sum() / total))
