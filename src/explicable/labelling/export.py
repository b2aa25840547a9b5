"""From the labelling database to a dataset, and the study's progress, quality and agreement.

The study's export, quality and attention settings are kept in the database (``meta``
key ``settings``, written at each server start), so ``label export``/``stats`` need only
the database; :class:`Settings` can override them.

Export: one record per plan and active participant (not excluded, not withdrawn) who
answered every step of it, in plan order then participant order: the plan's record with
the person's labels, ``source`` = ``human:<pseudonym>``, ``score`` (or null), ``id`` =
``<plan id>:human:<pseudonym>``, and the extra keys ``plan_id`` (the plan's own id),
``annotator`` (the pseudonym), ``answer`` (which revision counts: ``first`` or ``last``),
``revisions`` (answers given per step), ``step_seconds`` (from the step being shown to its
first answer), ``flags`` (the participant's quality flags); ``name`` and ``parameters``
(the recruitment link's) only when the settings ask for them.

Stats (:func:`study_stats`), over active participants:

* per participant: plans labelled and scored, steps answered, median seconds a step,
  attention checks passed, flags (``too-fast``, ``all-same``, ``attention``);
* per plan: participants assigned, labelled, scored;
* ``fleiss_kappa``: agreement on the *current* labels of the real actions ``a_1..a_N``
  (``a_0`` is always ``START``). An item is one step of one plan; its categories are the
  canonical label sets (``COLLECT``, ``COLLECT+STORE``, ``-`` = can't explain); every
  participant's counted answer counts, items with fewer than 2 answers are left out;
* ``cronbach_alpha``: consistency between each person's explicability ``θ`` of a plan
  (from their own labels) and their score of it normalised to ``[0, 1]`` as
  ``(score − 1) / 9`` — two items over all (participant, plan) pairs that have both, as
  the paper reports for its human study.
"""

from __future__ import annotations

import dataclasses
import json
import statistics
import time
from typing import Any

import numpy as np

from explicable.labelling.agreement import cronbach_alpha, fleiss_kappa
from explicable.labelling.storage import Participant, Progress, Storage
from explicable.labels.measures import theta
from explicable.labels.pairs import LabelPair
from explicable.labels.records import Record


@dataclasses.dataclass(frozen=True)
class Settings:
    """What the export counts and shows (see the module doc)."""

    answer: str = "last"
    names: bool = False
    parameters: bool = False
    min_seconds_per_step: float = 2.0
    same_answer_steps: int = 10
    attention: tuple[tuple[str, int, frozenset[str] | None, frozenset[str] | None], ...] = ()

    @classmethod
    def of(cls, storage: Storage, **override: Any) -> Settings:
        raw = json.loads(storage.meta("settings") or "{}")
        att = tuple((a["plan"], a["step"],
                     frozenset(a["current"]) if "current" in a else None,
                     frozenset(a["next"]) if "next" in a else None)
                    for a in raw.pop("attention", []))
        known = {f.name for f in dataclasses.fields(cls)} - {"attention"}
        kw = {k: v for k, v in raw.items() if k in known}
        kw.update({k: v for k, v in override.items() if v is not None})
        return cls(attention=att, **kw)

    @staticmethod
    def store(storage: Storage, config) -> None:
        """Keep a study file's settings in the database (``config``: a StudyConfig)."""
        raw = {**config["export"], **config["quality"], "attention": config["attention"]}
        storage.set_meta("settings", json.dumps(raw, sort_keys=True))


def _labels(prog: Progress, n: int, which: str) -> list[LabelPair] | None:
    if not all(i in prog.answers for i in range(n + 1)):
        return None
    pick = 0 if which == "first" else -1
    return [prog.answers[i][pick].label for i in range(n + 1)]


def _seconds(prog: Progress, n: int) -> list[float | None]:
    out = []
    for i in range(n + 1):
        revs, shown = prog.answers.get(i), prog.views.get(i)
        out.append(round(revs[0].answered - shown, 3) if revs and shown is not None else None)
    return out


def participant_quality(storage: Storage, who: Participant,
                        progress: dict[tuple[int, int], Progress], s: Settings
                        ) -> dict[str, Any]:
    """Median seconds a step, attention checks passed/checked and the flags of one person."""
    times: list[float] = []
    currents: list[LabelPair] = []
    passed = checked = 0
    gold = {(p, st): (c, nx) for p, st, c, nx in s.attention}
    for pid in who.plans:
        plan = storage.plan(pid)
        prog = progress.get((who.id, pid))
        if plan is None or prog is None:
            continue
        times += [t for t in _seconds(prog, plan.record.n) if t is not None]
        pick = 0 if s.answer == "first" else -1
        for step, revs in sorted(prog.answers.items()):
            label = revs[pick].label
            if step >= 1:
                currents.append(label)
            g = gold.get((plan.record.id, step))
            if g is not None:
                checked += 1
                cur, nxt = g
                passed += (cur is None or label.current == cur) and (nxt is None
                                                                      or label.next == nxt)
    median = statistics.median(times) if times else None
    flags = []
    if median is not None and len(times) >= 3 and median < s.min_seconds_per_step:
        flags.append("too-fast")
    if s.same_answer_steps and len(currents) >= s.same_answer_steps and \
            len({(lp.current, lp.next) for lp in currents}) == 1:
        flags.append("all-same")
    if passed < checked:
        flags.append("attention")
    return {"median_seconds": median, "attention_passed": passed,
            "attention_checked": checked, "flags": flags}


def export_records(storage: Storage, settings: Settings | None = None) -> list[Record]:
    """The fully labelled (plan, participant) pairs as dataset records (see module doc)."""
    s = settings or Settings.of(storage)
    progress = storage.all_progress()
    people = [p for p in storage.participants() if p.active]
    quality = {p.id: participant_quality(storage, p, progress, s) for p in people}
    out = []
    for plan in storage.plans():
        for who in people:
            prog = progress.get((who.id, plan.id))
            if prog is None:
                continue
            labels = _labels(prog, plan.record.n, s.answer)
            if labels is None:
                continue
            r = plan.record
            extra = dict(r.extra)
            extra.update({"plan_id": r.id, "annotator": who.pseudonym, "answer": s.answer,
                          "revisions": [len(prog.answers[i]) for i in range(r.n + 1)],
                          "step_seconds": _seconds(prog, r.n),
                          "flags": quality[who.id]["flags"]})
            if s.names:
                extra["name"] = who.name
            if s.parameters:
                extra["parameters"] = dict(who.params)
            out.append(dataclasses.replace(
                r, id=f"{r.id}:human:{who.pseudonym}", labels=labels,
                source=f"human:{who.pseudonym}", score=prog.score, extra=extra))
    return out


def _stamp(t: float | None) -> str | None:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(t)) if t is not None else None


def study_stats(storage: Storage, settings: Settings | None = None) -> dict[str, Any]:
    """Progress per participant and plan, quality flags, Fleiss' kappa on current labels,
    Cronbach's alpha (θ, score)."""
    s = settings or Settings.of(storage)
    plans = storage.plans()
    progress = storage.all_progress()
    everyone = storage.participants()
    people = [p for p in everyone if p.active]
    pick = 0 if s.answer == "first" else -1
    per = []
    for who in everyone:
        mine = {pid: progress.get((who.id, pid), Progress()) for pid in who.plans}
        by_id = {p.id: p for p in plans}
        last = max([r.answered for pr in mine.values() for revs in pr.answers.values()
                    for r in revs] + [pr.scored for pr in mine.values() if pr.scored]
                   or [None], key=lambda x: x or 0)
        q = participant_quality(storage, who, progress, s)
        per.append({
            "id": who.id, "pseudonym": who.pseudonym, "name": who.name,
            "parameters": who.params, "plans": len(who.plans),
            "plans_labelled": sum(_labels(pr, by_id[pid].record.n, s.answer) is not None
                                  for pid, pr in mine.items()),
            "plans_scored": sum(pr.score is not None for pr in mine.values()),
            "steps_answered": sum(len(pr.answers) for pr in mine.values()),
            "revisions": sum(len(r) for pr in mine.values() for r in pr.answers.values()),
            "finished": _stamp(who.finished), "last_activity": _stamp(last),
            "excluded": who.excluded, "withdrawn": who.withdrawn is not None, **q,
        })
    per_plan = []
    for p in plans:
        holders = [w for w in people if p.id in w.plans]
        done = [w for w in holders
                if _labels(progress.get((w.id, p.id), Progress()), p.record.n, s.answer)]
        per_plan.append({"id": p.record.id, "assigned": len(holders), "labelled": len(done),
                         "scored": sum(progress.get((w.id, p.id), Progress()).score is not None
                                       for w in holders)})

    # Fleiss' kappa: items = (plan, step >= 1); categories = canonical current label sets
    active = {w.id for w in people}
    cats: dict[str, int] = {}
    rows: list[dict[int, int]] = []
    for p in plans:
        for step in range(1, p.record.n + 1):
            row: dict[int, int] = {}
            for (aid, pid), prog in progress.items():
                if pid == p.id and aid in active and step in prog.answers:
                    key = "+".join(sorted(prog.answers[step][pick].label.current)) or "-"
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
        for (aid, pid), prog in progress.items():
            if pid != p.id or aid not in active or prog.score is None:
                continue
            labels = _labels(prog, p.record.n, s.answer)
            if labels is not None:
                pairs.append((theta(labels), (prog.score - 1) / 9))
    alpha = cronbach_alpha(pairs) if len(pairs) >= 2 else None

    return {
        "plans": len(plans), "annotators": per, "per_plan": per_plan,
        "answers": storage.answer_count(), "answer": s.answer,
        "fleiss_kappa": {"kappa": kappa, "items": len(rows),
                         "categories": sorted(cats, key=cats.__getitem__)},
        "cronbach_alpha": {"alpha": alpha, "pairs": len(pairs),
                           "mean_theta": float(np.mean([t for t, _ in pairs])) if pairs else None,
                           "mean_score": (float(np.mean([s for _, s in pairs])) * 9 + 1
                                          if pairs else None)},
    }
