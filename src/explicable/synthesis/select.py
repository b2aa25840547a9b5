"""Plan selection among candidates for one problem (spec section 6).

* :func:`expd_select` -- EXPD-SELECT: the candidate with the highest *predicted* ``θ``
  (or ``β``) under a learned :class:`~explicable.crf.estimator.LabelModel`;
* :func:`rand_select` -- RAND-SELECT: uniformly at random (seeded);
* :func:`oracle_select` -- ORACLE-SELECT (this project's upper bound): the highest
  *ground-truth* measure of the candidates' own labels.

Ties go to the earliest candidate. :func:`group_by_problem` splits a dataset into the
candidate sets of its problems.
"""

from __future__ import annotations

import random
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from explicable.errors import InputError
from explicable.labels.measures import beta, theta
from explicable.labels.records import Record

MEASURES: dict[str, Callable[[Sequence[Any]], float]] = {"theta": theta, "beta": beta}


@dataclass(frozen=True)
class Choice:
    """The selected candidate: its index in the candidate list, the record and the value of
    the measure it was chosen by (None for RAND-SELECT)."""

    index: int
    record: Record
    value: float | None
    #: how many candidates share the chosen value (the first of them is chosen)
    tied: int = 1


def _measure_index(by: str) -> int:
    if by not in MEASURES:
        raise InputError(f"unknown measure {by!r} (theta or beta)")
    return 0 if by == "theta" else 1


def _argmax(values: Sequence[float]) -> int:
    return max(range(len(values)), key=lambda i: (values[i], -i))


#: candidates as the selections take them: records, or one ``(name, records)`` group of
#: :func:`group_by_problem`
Candidates = Sequence[Record] | tuple[str, Sequence[Record]]


def _check(candidates: Candidates) -> Sequence[Record]:
    """The candidate records (a group's members); :class:`InputError` for none or for an
    item that is not a record."""
    if isinstance(candidates, tuple) and len(candidates) == 2 \
            and isinstance(candidates[0], str) and not isinstance(candidates[1], Record):
        candidates = candidates[1]   # one (name, records) group of group_by_problem
    if not candidates:
        raise InputError("no candidate plans to select from")
    for c in candidates:
        if not isinstance(c, Record):
            raise InputError(f"a candidate must be a dataset record, not {type(c).__name__} "
                             "(group_by_problem gives (name, records) pairs: select among "
                             "the records of one group)")
    return candidates


def expd_select(model: Any, candidates: Candidates, by: str = "theta") -> Choice:
    """EXPD-SELECT: the candidate whose predicted ``θ̂`` (``by="theta"``) or ``β̂`` is highest
    (``candidates``: records, or one ``(name, records)`` group of :func:`group_by_problem`)."""
    candidates = _check(candidates)
    k = _measure_index(by)
    values = [float(model.predict_measures(r)[k]) for r in candidates]
    i = _argmax(values)
    return Choice(i, candidates[i], values[i], values.count(values[i]))


def rand_select(candidates: Candidates, seed: int = 0) -> Choice:
    """RAND-SELECT: one candidate uniformly at random (same seed, same choice)."""
    candidates = _check(candidates)
    i = random.Random(seed).randrange(len(candidates))
    return Choice(i, candidates[i], None)


def oracle_select(candidates: Candidates, by: str = "theta") -> Choice:
    """ORACLE-SELECT: the candidate whose own (ground-truth) labels score highest."""
    candidates = _check(candidates)
    _measure_index(by)
    fn = MEASURES[by]
    values = []
    for r in candidates:
        if r.labels is None:
            raise InputError(f"record {r.id!r} has no labels; ORACLE-SELECT needs them")
        values.append(float(fn(r.labels)))
    i = _argmax(values)
    return Choice(i, candidates[i], values[i], values.count(values[i]))


def _public_key(r: Record) -> tuple:
    scenario = dict(r.scenario or {})
    scenario.pop("hidden", None)
    return (r.domain, tuple(sorted(r.public_goal)), repr(sorted(scenario.items())))


#: how :func:`group_by_problem` groups records
GROUPINGS = ("problem", "public-goal", "all")


def group_by_problem(records: Sequence[Record], by: str = "problem"
                     ) -> list[tuple[str, list[Record]]]:
    """The candidate sets of a dataset, in order of first appearance, each named by its
    first record's id: ``by="problem"`` groups records with the same domain and problem
    text; ``"public-goal"`` those with the same domain, public goal and scenario apart from
    its hidden goals (the candidates of E2, which differ in ``G'``); ``"all"`` puts every
    record in one group."""
    if by not in GROUPINGS:
        raise InputError(f"unknown grouping {by!r} ({', '.join(GROUPINGS)})")
    if by == "all":
        return [(records[0].id, list(records))] if records else []
    groups: dict[tuple, list[Record]] = {}
    for r in records:
        key = (r.domain, r.problem) if by == "problem" else _public_key(r)
        groups.setdefault(key, []).append(r)
    return [(members[0].id, members) for members in groups.values()]
