"""How sure the model is of θ̂ and β̂: label sequences sampled from the CRF's own
distribution over labellings of a plan, and the interval of θ and β over them.

:func:`sample_paths` draws label sequences from the linear-chain CRF's conditional
distribution ``p(y | x)`` exactly, by forward filtering and backward sampling (the forward
messages in log space from the model's state and transition scores, then each label drawn
given the one after it). :func:`measure_interval` turns them into an equal-tailed interval
of θ and β (default 95 %). The interval says how much the labelling the model predicts
could differ where the model is unsure (ambiguous steps, few training plans); it does not
include the error of the model itself (a model sure of a wrong rule has a narrow interval).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.special import logsumexp

from explicable.crf.decode import Item, ViterbiDecoder
from explicable.labels.measures import beta, theta
from explicable.labels.pairs import LabelPair

#: label sequences drawn per plan by default
SAMPLES = 200


def sample_paths(decoder: ViterbiDecoder, items: Sequence[Item], n: int,
                 rng: np.random.Generator) -> np.ndarray:
    """``(n, len(items))`` label indices (into ``decoder.labels``) drawn from ``p(y | x)``."""
    state = decoder.state_scores(items)
    trans = decoder.trans                      # [from, to]
    t_len, n_labels = state.shape
    alpha = np.empty((t_len, n_labels))
    alpha[0] = state[0]
    for t in range(1, t_len):
        alpha[t] = logsumexp(alpha[t - 1][:, None] + trans, axis=0) + state[t]
    out = np.empty((n, t_len), dtype=np.intp)

    def draw(logits: np.ndarray) -> np.ndarray:
        # one draw per row of ``logits`` (n, L): the Gumbel-max trick
        return np.argmax(logits + rng.gumbel(size=logits.shape), axis=1)

    out[:, -1] = draw(np.broadcast_to(alpha[-1], (n, n_labels)))
    for t in range(t_len - 2, -1, -1):
        out[:, t] = draw(alpha[t][None, :] + trans[:, out[:, t + 1]].T)
    return out


@dataclass(frozen=True)
class Interval:
    """Equal-tailed intervals of θ and β over sampled labellings."""

    theta: tuple[float, float]
    beta: tuple[float, float]
    samples: int
    level: float


def measure_interval(decoder: ViterbiDecoder, items: Sequence[Item], samples: int = SAMPLES,
                     seed: int = 0, level: float = 0.95) -> Interval:
    """The ``level`` interval of θ and β of a plan's labellings drawn from the model."""
    rng = np.random.default_rng(seed)
    paths = sample_paths(decoder, items, samples, rng)
    labels = [LabelPair.from_key(k) for k in decoder.labels]
    cache: dict[bytes, tuple[float, float]] = {}
    th = np.empty(samples)
    be = np.empty(samples)
    for i, row in enumerate(paths):
        key = row.tobytes()
        got = cache.get(key)
        if got is None:
            seq = [labels[j] for j in row]
            got = cache[key] = (theta(seq), beta(seq))
        th[i], be[i] = got
    lo, hi = (1 - level) / 2 * 100, (1 + level) / 2 * 100
    return Interval((float(np.percentile(th, lo)), float(np.percentile(th, hi))),
                    (float(np.percentile(be, lo)), float(np.percentile(be, hi))),
                    samples, level)
