"""The labelling study: which step an annotator sees next, and checking their answers.

Every annotator labels every plan, in dataset order, one step at a time: step ``0`` is the
start (the current label is ``START``; only the next task is asked), step ``i`` shows the
state before and after action ``a_i`` with the actions so far. After step ``N`` the plan
gets a 1-10 score. An annotator may revisit and revise a step already answered, never see a
step beyond the first unanswered one (future actions stay on the server).

Problems with a request raise :class:`StudyError` with the HTTP status to answer with.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from explicable.errors import InputError
from explicable.labelling.states import drawing, plan_states
from explicable.labelling.storage import Annotator, Storage, StoredPlan
from explicable.labels.pairs import START, LabelPair
from explicable.labels.records import iter_dataset_lines

MAX_NAME = 80


class StudyError(Exception):
    """A request the study refuses; ``status`` is the HTTP status code (4xx)."""

    def __init__(self, status: int, message: str):
        super().__init__(message)
        self.status = status
        self.message = message


@dataclass(frozen=True)
class Position:
    """Where an annotator stands in one plan: ``answered`` steps (a prefix ``0..k-1``),
    the first open step (``None`` when all are answered) and the score."""

    answered: int
    open_step: int | None
    score: int | None


class Study:
    """The study over the plans stored in ``storage``; ``base_dir`` resolves domain paths."""

    def __init__(self, storage: Storage, base_dir: str | Path | None = None):
        self.storage = storage
        self.base_dir = Path(base_dir) if base_dir is not None else None
        self._lock = threading.Lock()
        self._states: dict[int, list[list[str]] | None] = {}
        for p in storage.plans():
            self._states[p.id] = plan_states(p.record, self.base_dir, storage.path)

    @classmethod
    def open(cls, dataset_path: str | Path, db_path: str | Path) -> Study:
        """Load the dataset's plans into the database at ``db_path`` and open the study.

        Raises :class:`InputError` for a bad dataset line, a duplicate id or a plan that
        does not run in its problem (naming the line)."""
        records, seen = [], {}
        base = Path(dataset_path).parent
        for line, r in iter_dataset_lines(dataset_path):
            if r.id in seen:
                raise InputError(f"duplicate record id {r.id!r} (first on line {seen[r.id]})",
                                 dataset_path, line)
            seen[r.id] = line
            plan_states(r, base, dataset_path, line)  # checks the plan runs
            records.append(r)
        if not records:
            raise InputError("the dataset holds no plans", dataset_path)
        storage = Storage(db_path)
        storage.load_plans(records)
        return cls(storage, base)

    # -- annotators ----------------------------------------------------------------------
    def join(self, name: str) -> Annotator:
        name = " ".join(name.split())
        if not name:
            raise StudyError(422, "name must not be empty")
        if len(name) > MAX_NAME:
            raise StudyError(422, f"name longer than {MAX_NAME} characters")
        return self.storage.add_annotator(name)

    def authorize(self, annotator_id: int, token: str | None) -> Annotator:
        """The annotator ``annotator_id`` if ``token`` is theirs (401/403/404 otherwise)."""
        if not token:
            raise StudyError(401, "missing token: send 'Authorization: Bearer <token>' "
                                  "(POST /api/join gives one)")
        who = self.storage.annotator_by_token(token)
        if who is None:
            raise StudyError(401, "unknown token")
        if who.id != annotator_id:
            raise StudyError(403, f"this token belongs to another annotator, not to "
                                  f"annotator {annotator_id}")
        return who

    # -- positions -----------------------------------------------------------------------
    def _snapshot(self, annotator: Annotator) -> dict[int, Position]:
        """plan id -> the annotator's position in it (two queries)."""
        answers = self.storage.annotator_answers(annotator.id)
        scores = self.storage.annotator_scores(annotator.id)
        out = {}
        for p in self.storage.plans():
            got = answers.get(p.id, {})
            k = 0
            while k in got:
                k += 1
            out[p.id] = Position(k, k if k <= p.record.n else None, scores.get(p.id))
        return out

    def position(self, annotator: Annotator, plan: StoredPlan) -> Position:
        return self._snapshot(annotator)[plan.id]

    def current_plan(self, annotator: Annotator,
                     snap: dict[int, Position] | None = None) -> StoredPlan | None:
        """The first plan not yet fully labelled and scored, or None when all are done."""
        snap = self._snapshot(annotator) if snap is None else snap
        for p in self.storage.plans():
            pos = snap[p.id]
            if pos.open_step is not None or pos.score is None:
                return p
        return None

    def progress(self, annotator: Annotator,
                 snap: dict[int, Position] | None = None) -> dict[str, Any]:
        snap = self._snapshot(annotator) if snap is None else snap
        plans = self.storage.plans()
        done = steps = total_steps = 0
        for p in plans:
            pos = snap[p.id]
            steps += pos.answered
            total_steps += p.record.n + 1
            done += pos.open_step is None and pos.score is not None
        return {"plans_done": done, "plans_total": len(plans), "steps_answered": steps,
                "steps_total": total_steps}

    def _plan(self, record_id: str) -> StoredPlan:
        plan = self.storage.plan_by_record_id(record_id)
        if plan is None:
            raise StudyError(404, f"unknown plan {record_id!r}")
        return plan

    def _check_reachable(self, annotator: Annotator, plan: StoredPlan) -> Position:
        """Plans are labelled in order: a plan after the current one is not open yet."""
        snap = self._snapshot(annotator)
        current = self.current_plan(annotator, snap)
        if current is not None and plan.position > current.position:
            raise StudyError(409, f"plan {plan.record.id!r} is not open yet: finish plan "
                                  f"{current.record.id!r} first")
        return snap[plan.id]

    def _check_step(self, plan: StoredPlan, pos: Position, step: int) -> None:
        n = plan.record.n
        if not 0 <= step <= n:
            raise StudyError(422, f"step {step} out of range: plan {plan.record.id!r} has "
                                  f"steps 0..{n}")
        if step > pos.answered:
            raise StudyError(409, f"step {step} is not open yet: answer step {pos.answered} "
                                  "first")

    # -- views ---------------------------------------------------------------------------
    def next_view(self, annotator: Annotator) -> dict[str, Any]:
        """What the annotator should do now: a step, the score, or nothing (done)."""
        snap = self._snapshot(annotator)
        plan = self.current_plan(annotator, snap)
        if plan is None:
            return {"kind": "done", "progress": self.progress(annotator, snap)}
        pos = snap[plan.id]
        if pos.open_step is None:
            return self._score_view(annotator, plan, pos)
        return self._step_view(annotator, plan, pos.open_step)

    def step_view(self, annotator: Annotator, record_id: str, step: int) -> dict[str, Any]:
        """A step already answered (to review or revise it) or the open step."""
        plan = self._plan(record_id)
        pos = self._check_reachable(annotator, plan)
        self._check_step(plan, pos, step)
        return self._step_view(annotator, plan, step)

    def _plan_info(self, plan: StoredPlan) -> dict[str, Any]:
        r = plan.record
        return {"id": r.id, "index": plan.position, "domain": r.domain, "tasks": list(r.tasks),
                "public_goal": list(r.public_goal), "n": r.n}

    def _state(self, plan: StoredPlan, i: int) -> dict[str, Any]:
        states = self._states.get(plan.id)
        atoms = states[i] if states is not None else None
        return {"atoms": atoms, "drawing": drawing(plan.record, atoms)}

    def _step_view(self, annotator: Annotator, plan: StoredPlan, step: int) -> dict[str, Any]:
        r = plan.record
        answer = self.storage.answers(annotator.id, plan.id).get(step)
        return {
            "kind": "step", "annotator": annotator.id, "plan": self._plan_info(plan),
            "step": step,
            # only a_1 .. a_step: the actions after this step never leave the server
            "previous_actions": r.plan[:max(step - 1, 0)],
            "action": r.plan[step - 1] if step >= 1 else None,
            "before": self._state(plan, step - 1) if step >= 1 else None,
            "after": self._state(plan, step),
            "answer": answer.to_json() if answer is not None else None,
            "progress": self.progress(annotator),
        }

    def _score_view(self, annotator: Annotator, plan: StoredPlan, pos: Position
                    ) -> dict[str, Any]:
        r = plan.record
        return {"kind": "score", "annotator": annotator.id, "plan": self._plan_info(plan),
                "actions": list(r.plan), "after": self._state(plan, r.n), "score": pos.score,
                "progress": self.progress(annotator)}

    # -- answers -------------------------------------------------------------------------
    def answer(self, annotator: Annotator, record_id: str, step: int, current: list[str],
               next_: list[str]) -> LabelPair:
        """Check and store one step's answer (committed before returning)."""
        with self._lock:
            plan = self._plan(record_id)
            pos = self._check_reachable(annotator, plan)
            self._check_step(plan, pos, step)
            tasks = plan.record.tasks
            if step == 0:
                if current not in ([], [START]):
                    raise StudyError(422, f"step 0 is the start: its current label is always "
                                          f"{START}; send [] or [\"{START}\"]")
                current = [START]
            else:
                _check_tasks("current", current, tasks)
            _check_tasks("next", next_, tasks)
            label = LabelPair(frozenset(current), frozenset(next_))
            self.storage.save_answer(annotator.id, plan.id, step, label)
            return label

    def score(self, annotator: Annotator, record_id: str, score: int) -> int:
        """Store the 1-10 score of a fully labelled plan."""
        with self._lock:
            plan = self._plan(record_id)
            pos = self._check_reachable(annotator, plan)
            if pos.open_step is not None:
                raise StudyError(409, f"plan {record_id!r} is not fully labelled yet: answer "
                                      f"step {pos.open_step} first")
            if not 1 <= score <= 10:
                raise StudyError(422, f"score must be from 1 to 10, not {score}")
            self.storage.save_score(annotator.id, plan.id, score)
            return score


def _check_tasks(which: str, names: list[str], tasks: list[str]) -> None:
    if len(set(names)) != len(names):
        raise StudyError(422, f"{which}: a task is listed twice")
    for t in names:
        if t not in tasks:
            raise StudyError(422, f"{which}: unknown task {t!r} (this plan's tasks: "
                                  f"{', '.join(tasks)}; [] means none)")
