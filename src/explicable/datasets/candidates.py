"""K*'s plans as dataset records (:func:`candidate_records`, ``source: "kstar"``) for
``explicable score`` and ``explicable select``; the K* search itself is
:mod:`explicable.search.kstar`."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from explicable.labels.records import Record
from explicable.search.kstar import TopPlans

#: the ``source`` of the records written by :func:`candidate_records`
SOURCE = "kstar"


def candidate_records(result: TopPlans, *, domain: str, problem_text: str,
                      tasks: Sequence[str], public_goal: Sequence[str], id_prefix: str,
                      scenario: dict[str, Any] | None = None) -> list[Record]:
    """The plans of ``result`` as unlabelled dataset records (``source: "kstar"``), one a
    plan in ``result``'s order; each keeps its ``cost`` and ``rank`` (0 = cheapest) as
    extra keys. ``domain`` is the record's domain (a built-in name or a path relative to
    the dataset file)."""
    width = max(3, len(str(len(result.plans) - 1)))
    return [Record(id=f"{id_prefix}-{i:0{width}d}", domain=domain, plan=list(plan),
                   tasks=list(tasks), problem=problem_text, scenario=scenario,
                   public_goal=list(public_goal), labels=None, source=SOURCE,
                   extra={"cost": cost, "rank": i})
            for i, (plan, cost) in enumerate(zip(result.plans, result.costs, strict=True))]
