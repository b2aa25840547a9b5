"""The experiments of ``explicable reproduce``, in report order.

Adding an experiment is one line here: write a module ``eN.py`` whose ``EXPERIMENT``
satisfies :class:`explicable.experiments.protocol.Experiment` and list it in
:data:`EXPERIMENTS`.
"""

from __future__ import annotations

from explicable.errors import InputError
from explicable.experiments import e1, e2, e3_e4, e6, e7, e8, e9
from explicable.experiments.prepare import SHARED
from explicable.experiments.protocol import Experiment, Preparation

#: every experiment, in report order
EXPERIMENTS: tuple[Experiment, ...] = (e1.EXPERIMENT, e2.EXPERIMENT, e3_e4.EXPERIMENT,
                                       e6.EXPERIMENT, e7.EXPERIMENT, e8.EXPERIMENT,
                                       e9.EXPERIMENT)


def names() -> tuple[str, ...]:
    """All experiment names, in report order (``E1`` … ``E6``)."""
    return tuple(n for exp in EXPERIMENTS for n in exp.names)


def schema() -> dict[str, tuple[tuple[str, ...], bool]]:
    """The results.json entries of all experiments: name -> (row keys, is a list)."""
    return {n: keys for exp in EXPERIMENTS for n, keys in exp.schema.items()}


def preparations() -> dict[str, Preparation]:
    """Every preparation step by name: the experiments' own, then the shared ones."""
    out: dict[str, Preparation] = {}
    for exp in EXPERIMENTS:
        out.update(exp.preparations)
    return {**out, **SHARED}


def parse_only(text: str | None) -> tuple[str, ...]:
    """``--only E1,E3`` -> ``("E1", "E3")`` (all when None); :class:`InputError` for an
    unknown name."""
    every = names()
    if not text:
        return every
    asked = [t.strip().upper() for t in text.split(",") if t.strip()]
    bad = [n for n in asked if n not in every]
    if bad or not asked:
        raise InputError(f"--only: unknown experiment(s) {', '.join(bad) or '(none)'}; "
                         f"choose from {', '.join(every)}")
    return tuple(n for n in every if n in asked)
