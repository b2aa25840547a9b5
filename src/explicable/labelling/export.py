"""From the labelling database to a dataset, and the study's progress and agreement.

Export: one record per plan and annotator who answered every step of it, in plan order
then annotator order: the plan's record with the person's labels, ``source`` =
``human:<annotator id>``, ``score`` (or null when not scored yet), ``id`` =
``<plan id>:human:<annotator id>``, and the extra keys ``plan_id`` (the plan's own id) and
``annotator`` (the name given when joining).

Stats (:func:`study_stats`):

* per annotator: plans fully labelled, plans scored, steps answered, last activity;
* ``fleiss_kappa``: agreement on the *current* labels of the real actions ``a_1..a_N``
  (``a_0`` is always ``START``). An item is one step of one plan; its categories are the
  canonical label sets (``COLLECT``, ``COLLECT+STORE``, ``-`` = can't explain); every
  answer counts, items with fewer than 2 answers are left out;
* ``cronbach_alpha``: consistency between each person's explicability ``θ`` of a plan
  (from their own labels) and their score of it normalised to ``[0, 1]`` as
  ``(score − 1) / 9`` — two items over all (annotator, plan) pairs that have both, as the
  paper reports for its human study.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from explicable.labelling.agreement import cronbach_alpha, fleiss_kappa
from explicable.labelling.storage import Storage
from explicable.labels.measures import theta
from explicable.labels.pairs import LabelPair
from explicable.labels.records import Record


def _complete(answers: dict[int, LabelPair], n: int) -> list[LabelPair] | None:
    if not all(i in answers for i in range(n + 1)):
        return None
    return [answers[i] for i in range(n + 1)]


def export_records(storage: Storage) -> list[Record]:
    """The fully labelled (plan, annotator) pairs as dataset records (see module doc)."""
    answers = storage.all_answers()
    scores = storage.all_scores()
    out = []
    annotators = storage.annotators()
    for plan in storage.plans():
        for a in annotators:
            labels = _complete(answers.get((a.id, plan.id), {}), plan.record.n)
            if labels is None:
                continue
            r = plan.record
            extra = dict(r.extra)
            extra.update({"plan_id": r.id, "annotator": a.name})
            out.append(dataclasses.replace(
                r, id=f"{r.id}:human:{a.id}", labels=labels, source=f"human:{a.id}",
                score=scores.get((a.id, plan.id)), extra=extra))
    return out


def study_stats(storage: Storage) -> dict[str, Any]:
    """Progress per annotator, Fleiss' kappa on current labels, Cronbach's alpha (θ, score)."""
    plans = storage.plans()
    answers = storage.all_answers()
    scores = storage.all_scores()
    last = storage.last_activity()
    per = []
    for a in storage.annotators():
        labelled = sum(_complete(answers.get((a.id, p.id), {}), p.record.n) is not None
                       for p in plans)
        per.append({
            "id": a.id, "name": a.name, "plans_labelled": labelled,
            "plans_scored": sum((a.id, p.id) in scores for p in plans),
            "steps_answered": sum(len(answers.get((a.id, p.id), {})) for p in plans),
            "last_activity": (time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(last[a.id]))
                              if a.id in last else None),
        })

    # Fleiss' kappa: items = (plan, step >= 1); categories = canonical current label sets
    cats: dict[str, int] = {}
    rows: list[dict[int, int]] = []
    for p in plans:
        for step in range(1, p.record.n + 1):
            row: dict[int, int] = {}
            for (_, pid), got in answers.items():
                if pid == p.id and step in got:
                    key = "+".join(sorted(got[step].current)) or "-"
                    c = cats.setdefault(key, len(cats))
                    row[c] = row.get(c, 0) + 1
            if sum(row.values()) >= 2:
                rows.append(row)
    matrix = np.zeros((len(rows), max(len(cats), 1)))
    for i, row in enumerate(rows):
        for c, v in row.items():
            matrix[i, c] = v
    kappa = fleiss_kappa(matrix) if rows else None

    # Cronbach's alpha between θ and the normalised score
    pairs = []
    for p in plans:
        for (aid, pid), got in answers.items():
            if pid != p.id or (aid, pid) not in scores:
                continue
            labels = _complete(got, p.record.n)
            if labels is not None:
                pairs.append((theta(labels), (scores[(aid, pid)] - 1) / 9))
    alpha = cronbach_alpha(pairs) if len(pairs) >= 2 else None

    return {
        "plans": len(plans), "annotators": per, "answers": storage.answer_count(),
        "fleiss_kappa": {"kappa": kappa, "items": len(rows),
                         "categories": sorted(cats, key=cats.__getitem__)},
        "cronbach_alpha": {"alpha": alpha, "pairs": len(pairs),
                           "mean_theta": float(np.mean([t for t, _ in pairs])) if pairs else None,
                           "mean_score": (float(np.mean([s for _, s in pairs])) * 9 + 1
                                          if pairs else None)},
    }
