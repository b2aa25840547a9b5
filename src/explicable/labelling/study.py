"""The labelling study: who takes part, which plans they label, which step they see next,
and checking their answers.

Each participant labels the plans assigned to them at joining (:meth:`Study.join`: every
plan to ``k`` participants, balanced, in an order drawn from the study's seed), one step at
a time: step ``0`` is the start (its current label is ``START``; only the next task is
asked), step ``i`` shows the state before and after action ``a_i``. After step ``N`` the
plan gets a 1-10 score. Future actions never leave the server.

Answers cannot change with hindsight: step ``k`` is *locked* once step ``k + 1`` has been
shown (step ``N`` once the plan is scored; the score page shows nothing new, so the
participant may go back from it to step ``N``). Until then a step may be answered again;
every answer is kept as a new revision, and a client that says which revision it saw
(``revision``) gets 409 when another tab answered meanwhile. Locked steps can be viewed,
not changed. A score is final.

Problems with a request raise :class:`StudyError` with the HTTP status to answer with.
"""

from __future__ import annotations

import random
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from explicable.errors import InputError
from explicable.labelling.config import StudyConfig, default_study
from explicable.labelling.sentences import Phrasing, changes, describe, phrasing_for
from explicable.labelling.states import drawing, plan_states
from explicable.labelling.storage import Participant, Progress, Storage, StoredPlan
from explicable.labelling.text import clean_name
from explicable.labels.pairs import START, LabelPair
from explicable.labels.records import Record, iter_dataset_lines

MAX_NAME = 80
MAX_PARAM = 200


class StudyError(Exception):
    """A request the study refuses; ``status`` is the HTTP status code (4xx)."""

    def __init__(self, status: int, message: str):
        super().__init__(message)
        self.status = status
        self.message = message


@dataclass(frozen=True)
class Position:
    """Where a participant stands in one plan: the first unanswered step (``n + 1`` when
    all are answered), the latest revision per answered step, and the score."""

    open_step: int
    revisions: dict[int, int]
    views: dict[int, float]
    score: int | None
    latest: dict[int, LabelPair]

    def locked(self, step: int, n: int) -> bool:
        if self.score is not None:
            return True
        return step < n and (step + 1) in self.views


def read_plans(path: str | Path) -> list[Record]:
    """The records of a dataset of plans to label, each checked to run in its problem."""
    records, seen = [], {}
    base = Path(path).parent
    for line, r in iter_dataset_lines(path):
        if r.id in seen:
            raise InputError(f"duplicate record id {r.id!r} (first on line {seen[r.id]})",
                             path, line)
        seen[r.id] = line
        plan_states(r, base, path, line)  # checks the plan runs
        records.append(r)
    if not records:
        raise InputError("the dataset holds no plans", path)
    return records


class Study:
    """The study over the plans stored in ``storage``, run as ``config`` says."""

    def __init__(self, storage: Storage, config: StudyConfig | None = None,
                 base_dir: str | Path | None = None, practice: list[Record] | None = None):
        self.storage = storage
        self.config = config or default_study()
        self.base_dir = Path(base_dir) if base_dir is not None else None
        self._lock = storage.lock   # one lock: no lock-order inversion with storage
        self._joins: dict[str, deque[float]] = {}
        self._states: dict[int, list[list[str]] | None] = {}
        self._phrasing: dict[str, Phrasing] = {}
        for p in storage.plans():
            self._states[p.id] = plan_states(p.record, self.base_dir, storage.path)
        self.practice = practice or []
        self._practice_states = [plan_states(r, self._practice_base(), None)
                                 for r in self.practice]
        self.gold = {(a.plan, a.step): a for a in self.config.attention}
        self._check_config()

    def _practice_base(self) -> Path | None:
        p = self.config.practice_path()
        return p.parent if p is not None else None

    @classmethod
    def open(cls, dataset_path: str | Path, db_path: str | Path,
             config: StudyConfig | None = None) -> Study:
        """Load the dataset's plans into the database at ``db_path`` and open the study.

        Raises :class:`InputError` for a bad dataset line, a duplicate id, a plan that does
        not run in its problem (naming the line), a study file that does not fit the plans,
        or a database that is not this study's."""
        config = config or default_study()
        records = read_plans(dataset_path)
        practice = []
        if config.practice_path() is not None:
            practice = read_plans(config.practice_path())
        _check_attention(config, records)
        storage = Storage(db_path)
        try:
            storage.bind(records, config.design())
            if config["participants"]["mode"] == "invite":
                storage.ensure_invitations(config["participants"]["invitations"])
            return cls(storage, config, Path(dataset_path).parent, practice)
        except BaseException:
            storage.close()
            raise

    def _check_config(self) -> None:
        """Every template names an action schema or predicate of some plan's domain."""
        known: dict[str, set[str]] = {"actions": set(), "goals": set()}
        readable = True
        for p in [*self.storage.plans(), *self.practice]:
            k = self.phrasing(p).known
            readable = readable and bool(k["actions"])
            for table in known:
                known[table] |= k[table]
        if not readable:
            return
        for table, what in (("actions", "action"), ("goals", "predicate")):
            for name in self.config[table]:
                if name not in known[table]:
                    raise InputError(f"{table}.{name}: no domain of the plans has the {what} "
                                     f"{name!r} (they have "
                                     f"{', '.join(sorted(known[table]))})", self.config.where)

    def phrasing(self, record: Record | StoredPlan) -> Phrasing:
        if isinstance(record, StoredPlan):
            record = record.record
        ph = self._phrasing.get(record.domain)
        if ph is None:
            ph = phrasing_for(record.domain, self.base_dir, self.config["actions"],
                              self.config["goals"], self.config.where)
            self._phrasing[record.domain] = ph
        return ph

    # -- what everyone may read ----------------------------------------------------------
    def plans_per_participant(self) -> int:
        n = self.config["assignment"]["plans_per_participant"]
        plans = len(self.storage.plans())
        return min(n, plans) if n else plans

    def info(self) -> dict[str, Any]:
        """The study as the first page needs it (no secrets)."""
        c = self.config
        plans = self.storage.plans()
        m = self.plans_per_participant()
        mean_steps = sum(p.record.n + 1 for p in plans) / max(len(plans), 1)
        est = c["estimate"]
        seconds = m * (mean_steps * est["seconds_per_step"] + est["seconds_per_plan"])
        if self.practice:
            seconds += sum((r.n + 1) * est["seconds_per_step"] for r in self.practice)
        tasks = sorted({t for p in plans for t in p.record.tasks})
        return {
            "title": c["title"], "consent": c.page("consent"),
            "instructions": c.page("instructions"),
            "tasks": [{"name": t, "words": c["tasks"].get(t, "")} for t in tasks],
            "mode": c["participants"]["mode"], "ask_name": c["participants"]["ask_name"],
            "url_parameters": c["participants"]["url_parameters"],
            "plans": m, "minutes": max(1, round(seconds / 60)),
            "practice": len(self.practice), "full": self._full(),
        }

    def practice_plans(self) -> list[dict[str, Any]]:
        """The practice plans, every step at once (nothing of them is recorded)."""
        out = []
        for i, r in enumerate(self.practice):
            states = self._practice_states[i]
            plan = self._plan_info(r, i, len(self.practice))
            steps = [self._step_payload(r, states, k) for k in range(r.n + 1)]
            out.append({"plan": plan, "steps": steps,
                        "score": self._score_payload(r, states)})
        return out

    # -- participants --------------------------------------------------------------------
    def _full(self) -> bool:
        cap = self.config["participants"]["cap"]
        active = [p for p in self.storage.participants() if p.withdrawn is None]
        if self.config["participants"]["mode"] == "open" and len(active) >= cap:
            return True
        return self._assignable() == []

    def _assignable(self, exclude: int | None = None) -> list[StoredPlan]:
        """Plans that still need participants (all when ``annotators_per_plan`` is 0)."""
        k = self.config["assignment"]["annotators_per_plan"]
        plans = self.storage.plans()
        if not k:
            return plans
        counts = self._counts(exclude)
        return [p for p in plans if counts[p.id] < k]

    def _counts(self, exclude: int | None = None) -> dict[int, int]:
        counts = {p.id: 0 for p in self.storage.plans()}
        gold = {p for p, _ in self.gold}
        for who in self.storage.participants():
            if who.active and who.id != exclude:
                for pid in who.plans:
                    plan = self.storage.plan(pid)
                    if plan is not None and plan.record.id not in gold:
                        counts[pid] += 1
        return counts

    def _rate_limit(self, client: str) -> None:
        limit = self.config["participants"]["joins_per_minute"]
        now = time.monotonic()
        q = self._joins.setdefault(client, deque())
        while q and now - q[0] > 60:
            q.popleft()
        if len(q) >= limit:
            raise StudyError(429, f"too many joins from this address (at most {limit} a "
                                  "minute); wait a minute")
        q.append(now)

    def join(self, name: str | None, params: dict[str, str] | None = None,
             invitation: str | None = None, client: str = "") -> tuple[Participant, bool]:
        """A new participant (or, for a known invitation, the one who holds it: ``True``
        second). Assigns their plans (see the module doc)."""
        c = self.config["participants"]
        with self._lock:
            self._rate_limit(client)
            if c["mode"] == "invite":
                if not invitation:
                    raise StudyError(403, "this study is by invitation: open the link you "
                                          "were given")
                if not self.storage.invitation_exists(invitation):
                    raise StudyError(403, "unknown invitation")
                known = self.storage.participant_by_invitation(invitation)
                if known is not None:
                    if known.withdrawn is not None:
                        raise StudyError(403, "this invitation was withdrawn from the study")
                    return known, True
            elif invitation:
                raise StudyError(422, "this study takes no invitations")
            if c["ask_name"] or name:
                try:
                    name = clean_name(name or "", MAX_NAME)
                except ValueError as exc:
                    raise StudyError(422, f"name {exc}") from None
            kept = {}
            for key, value in (params or {}).items():
                if key not in c["url_parameters"]:
                    continue
                try:
                    kept[key] = clean_name(value, MAX_PARAM)
                except ValueError as exc:
                    raise StudyError(422, f"parameter {key}: {exc}") from None
            with self.storage.transaction():
                active = [p for p in self.storage.participants() if p.withdrawn is None]
                if c["mode"] == "open" and len(active) >= c["cap"]:
                    raise StudyError(409, "the study is full: no more participants are "
                                          "needed, thank you")
                plans = self._assign(len(self.storage.participants()) + 1)
                who = self.storage.add_participant(name or "", kept, plans, invitation)
            return who, False

    def _assign(self, seq: int) -> list[int]:
        """The plan ids of participant number ``seq``: the ``m`` least-assigned plans
        (ties broken by the seeded shuffle), then the attention-check plans; their order
        drawn from ``seed`` and ``seq`` unless ``order = "dataset"``."""
        a = self.config["assignment"]
        rng = random.Random(f"{self.config['seed']}:{seq}")
        gold = {p for p, _ in self.gold}
        counts = self._counts()
        k = a["annotators_per_plan"]
        free = [p for p in self.storage.plans() if p.record.id not in gold
                and (not k or counts[p.id] < k)]
        if not free:
            raise StudyError(409, "the study is full: every plan has its annotators, "
                                  "thank you")
        rng.shuffle(free)
        free.sort(key=lambda p: counts[p.id])
        m = a["plans_per_participant"] or len(free)
        chosen = free[:m] + [p for p in self.storage.plans() if p.record.id in gold]
        if a["order"] == "random":
            rng.shuffle(chosen)
        else:
            chosen.sort(key=lambda p: p.position)
        return [p.id for p in chosen]

    def authorize(self, participant_id: int, token: str | None) -> Participant:
        """The participant ``participant_id`` if ``token`` is theirs (401/403 otherwise)."""
        if not token:
            raise StudyError(401, "missing token: send 'Authorization: Bearer <token>' "
                                  "(POST /api/join gives one)")
        who = self.storage.participant_by_token(token)
        if who is None:
            raise StudyError(401, "unknown token")
        if who.id != participant_id:
            raise StudyError(403, f"this token belongs to another annotator, not to "
                                  f"annotator {participant_id}")
        if who.withdrawn is not None:
            raise StudyError(410, "you have withdrawn from the study; your answers were "
                                  "deleted")
        return who

    def withdraw(self, who: Participant) -> None:
        with self._lock:
            self.storage.withdraw(who.id)

    # -- positions -----------------------------------------------------------------------
    def _positions(self, who: Participant) -> dict[int, Position]:
        prog = self.storage.progress(who.id)
        out = {}
        for pid in who.plans:
            got = prog.get(pid, Progress())
            k = 0
            while k in got.answers:
                k += 1
            out[pid] = Position(k, {s: revs[-1].revision for s, revs in got.answers.items()},
                                got.views, got.score,
                                {s: revs[-1].label for s, revs in got.answers.items()})
        return out

    def _current(self, who: Participant, pos: dict[int, Position]) -> StoredPlan | None:
        for pid in who.plans:
            if pos[pid].score is None:
                return self.storage.plan(pid)
        return None

    def progress(self, who: Participant, pos: dict[int, Position] | None = None
                 ) -> dict[str, Any]:
        pos = self._positions(who) if pos is None else pos
        done = steps = total = 0
        for pid in who.plans:
            plan = self.storage.plan(pid)
            assert plan is not None
            steps += min(pos[pid].open_step, plan.record.n + 1)
            total += plan.record.n + 1
            done += pos[pid].score is not None
        return {"plans_done": done, "plans_total": len(who.plans), "steps_answered": steps,
                "steps_total": total}

    def _mine(self, who: Participant, record_id: str) -> StoredPlan:
        plan = self.storage.plan_by_record_id(record_id)
        if plan is None:
            raise StudyError(404, f"unknown plan {record_id!r}")
        if plan.id not in who.plans:
            raise StudyError(404, f"plan {record_id!r} is not one of your plans")
        return plan

    def _check_current(self, who: Participant, plan: StoredPlan, pos: dict[int, Position]
                       ) -> Position:
        current = self._current(who, pos)
        p = pos[plan.id]
        if p.score is not None:
            raise StudyError(409, f"plan {plan.record.id!r} is finished and scored: its "
                                  "answers can no longer change")
        if current is not None and current.id != plan.id:
            raise StudyError(409, f"plan {plan.record.id!r} is not open yet: finish plan "
                                  f"{current.record.id!r} first")
        return p

    # -- views ---------------------------------------------------------------------------
    def next_view(self, who: Participant) -> dict[str, Any]:
        """What the participant should do now: a step, the score, or nothing (done)."""
        with self._lock:
            pos = self._positions(who)
            plan = self._current(who, pos)
            if plan is None:
                if who.finished is None:
                    self.storage.set_finished(who.id)
                return self._done_view(who, pos)
            p = pos[plan.id]
            if p.open_step > plan.record.n:
                if plan.record.n + 1 not in p.views:
                    self.storage.add_view(who.id, plan.id, plan.record.n + 1)
                return self._score_view(who, plan, pos)
            if p.open_step not in p.views:
                self.storage.add_view(who.id, plan.id, p.open_step)
            return self._step_view(who, plan, p.open_step, pos)

    def step_view(self, who: Participant, record_id: str, step: int) -> dict[str, Any]:
        """A step already answered (to review it; to revise it while not locked) or the
        open step of a plan the participant has reached."""
        with self._lock:
            plan = self._mine(who, record_id)
            pos = self._positions(who)
            current = self._current(who, pos)
            index = who.plans.index(plan.id)
            if current is not None and index > who.plans.index(current.id):
                raise StudyError(409, f"plan {record_id!r} is not open yet: finish plan "
                                      f"{current.record.id!r} first")
            p = pos[plan.id]
            self._check_step(plan, p, step)
            if step == p.open_step:
                self.storage.add_view(who.id, plan.id, step)
            return self._step_view(who, plan, step, self._positions(who))

    def _check_step(self, plan: StoredPlan, p: Position, step: int) -> None:
        n = plan.record.n
        if not 0 <= step <= n:
            raise StudyError(422, f"step {step} out of range: plan {plan.record.id!r} has "
                                  f"steps 0..{n}")
        if step > p.open_step:
            raise StudyError(409, f"step {step} is not open yet: answer step {p.open_step} "
                                  "first")

    def _plan_info(self, r: Record, index: int, of: int) -> dict[str, Any]:
        words = self.config["tasks"]
        ph = self.phrasing(r)
        return {"id": r.id, "index": index, "of": of, "domain": r.domain,
                "tasks": list(r.tasks), "task_words": {t: words.get(t, "") for t in r.tasks},
                "public_goal": list(r.public_goal),
                "goal_text": [ph.goal(g) for g in r.public_goal], "n": r.n}

    def _state(self, r: Record, states: list[list[str]] | None, i: int) -> dict[str, Any]:
        atoms = states[i] if states is not None else None
        d = drawing(r, atoms)
        return {"atoms": atoms, "drawing": d, "description": describe(d)}

    def _step_payload(self, r: Record, states: list[list[str]] | None, step: int
                      ) -> dict[str, Any]:
        ph = self.phrasing(r)
        before = states[step - 1] if states is not None and step >= 1 else None
        after = states[step] if states is not None else None
        ch = changes(before, after)
        gold = self.gold.get((r.id, step))
        return {
            "kind": "step", "step": step,
            # only a_1 .. a_step: the actions after this step never leave the server
            "previous_actions": r.plan[:max(step - 1, 0)],
            "previous_text": [ph.action(a) for a in r.plan[:max(step - 1, 0)]],
            "action": r.plan[step - 1] if step >= 1 else None,
            "action_text": ph.action(r.plan[step - 1]) if step >= 1 else None,
            "before": self._state(r, states, step - 1) if step >= 1 else None,
            "after": self._state(r, states, step),
            "changes": {k: [{"atom": a, "text": ph.goal(a)} for a in v] for k, v in ch.items()},
            "instruction": gold.instruction if gold is not None and gold.instruction else None,
        }

    def _score_payload(self, r: Record, states: list[list[str]] | None) -> dict[str, Any]:
        ph = self.phrasing(r)
        return {"kind": "score", "actions": list(r.plan),
                "actions_text": [ph.action(a) for a in r.plan],
                "after": self._state(r, states, r.n)}

    def _step_view(self, who: Participant, plan: StoredPlan, step: int,
                   pos: dict[int, Position]) -> dict[str, Any]:
        r = plan.record
        p = pos[plan.id]
        answer = p.latest.get(step)
        return {
            **self._step_payload(r, self._states.get(plan.id), step),
            "annotator": who.id,
            "plan": self._plan_info(r, who.plans.index(plan.id), len(who.plans)),
            "answer": answer.to_json() if answer is not None else None,
            "revision": p.revisions.get(step, 0),
            "locked": p.locked(step, r.n),
            "open_step": p.open_step,
            "progress": self.progress(who, pos),
        }

    def _score_view(self, who: Participant, plan: StoredPlan, pos: dict[int, Position]
                    ) -> dict[str, Any]:
        r = plan.record
        return {**self._score_payload(r, self._states.get(plan.id)), "annotator": who.id,
                "plan": self._plan_info(r, who.plans.index(plan.id), len(who.plans)),
                "score": pos[plan.id].score, "progress": self.progress(who, pos)}

    def _done_view(self, who: Participant, pos: dict[int, Position]) -> dict[str, Any]:
        c = self.config["completion"]
        return {"kind": "done", "progress": self.progress(who, pos),
                "completion": {"code": c["code"], "redirect": c["redirect"]},
                "debrief": self.config.page("debrief")}

    # -- answers -------------------------------------------------------------------------
    def answer(self, who: Participant, record_id: str, step: int, current: list[str],
               next_: list[str], revision: int | None = None) -> tuple[LabelPair, int]:
        """Check and store one step's answer (committed before returning); the label and
        its revision number."""
        with self._lock, self.storage.transaction():
            plan = self._mine(who, record_id)
            pos = self._positions(who)
            p = self._check_current(who, plan, pos)
            self._check_step(plan, p, step)
            n = plan.record.n
            if p.locked(step, n):
                raise StudyError(409, f"step {step} is locked: step {step + 1} has been "
                                      "shown, so its answer can no longer change")
            have = p.revisions.get(step, 0)
            if revision is not None and revision != have:
                raise StudyError(409, f"step {step} was answered meanwhile (revision {have}, "
                                      f"you saw {revision}), perhaps in another tab: reload "
                                      "the page")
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
            rev = self.storage.add_answer(who.id, plan.id, step, label)
            return label, rev

    def score(self, who: Participant, record_id: str, score: int) -> int:
        """Store the 1-10 score of a fully labelled plan (final)."""
        with self._lock, self.storage.transaction():
            plan = self._mine(who, record_id)
            pos = self._positions(who)
            p = self._check_current(who, plan, pos)
            if p.open_step <= plan.record.n:
                raise StudyError(409, f"plan {record_id!r} is not fully labelled yet: answer "
                                      f"step {p.open_step} first")
            if not 1 <= score <= 10:
                raise StudyError(422, f"score must be from 1 to 10, not {score}")
            self.storage.save_score(who.id, plan.id, score)
            return score


def _check_tasks(which: str, names: list[str], tasks: list[str]) -> None:
    if len(set(names)) != len(names):
        raise StudyError(422, f"{which}: a task is listed twice")
    for t in names:
        if t not in tasks:
            raise StudyError(422, f"{which}: unknown task {t!r} (this plan's tasks: "
                                  f"{', '.join(tasks)}; [] means none)")


def _check_attention(config: StudyConfig, records: list[Record]) -> None:
    by_id = {r.id: r for r in records}
    for i, a in enumerate(config.attention):
        key = f"attention[{i}]"
        r = by_id.get(a.plan)
        if r is None:
            raise InputError(f"{key}.plan: no plan {a.plan!r} in the dataset", config.where)
        if not 0 <= a.step <= r.n:
            raise InputError(f"{key}.step: plan {a.plan!r} has steps 0..{r.n}, not {a.step}",
                             config.where)
        for which, names in (("current", a.current), ("next", a.next)):
            for t in names or ():
                if t not in r.tasks and not (which == "current" and t == START):
                    raise InputError(f"{key}.{which}: {t!r} is not a task of plan "
                                     f"{a.plan!r} ({', '.join(r.tasks)})", config.where)
