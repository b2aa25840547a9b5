"""What FF-EXPD checks before it returns a plan (:mod:`explicable.synthesis.anytime`).

* :func:`tidy`: no loops and no removable actions. A search led by a learned model can
  wander where the model rewards it (a load and an unload of the same package, a detour
  back to a cell) when the model has seen few plans like these; a plan that comes back to
  a state, or that still reaches the goal without one of its actions, is cut down until
  every action is needed.
* :func:`unsure`: whether the model is sure enough of the task to be trusted: its
  cross-validated accuracy (stored in the model file) and the share of a plan's features it
  never saw in training.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence

from explicable.crf.estimator import LabelModel
from explicable.model.simulate import trajectory
from explicable.model.task import Operator, Task
from explicable.synthesis.improve import removable

#: above this share of a plan's features unseen in training the model is out of its
#: training distribution
MAX_UNSEEN = 0.5


def cut_loops(task: Task, plan: Sequence[Operator]) -> list[Operator]:
    """``plan`` without its loops: wherever a state comes again, the actions between its
    first and last visits go (the rest of the plan runs as before)."""
    out = list(plan)
    while True:
        states = trajectory(task, out)
        last = {s: j for j, s in enumerate(states)}
        for i, s in enumerate(states):
            j = last[s]
            if j > i:
                out = out[:i] + out[j:]
                break
        else:
            return out


def tidy(task: Task, plan: Sequence[Operator]) -> list[Operator]:
    """``plan`` with neither loops nor removable actions: loops cut (:func:`cut_loops`),
    then, while some action can go with the rest still a plan, the first such action
    removed (:func:`explicable.synthesis.improve.removable`). A valid plan stays valid and
    never costs more."""
    out = cut_loops(task, plan)
    while (i := removable(task, out)) is not None:
        shorter = out[:i] + out[i + 1:]
        looped = cut_loops(task, out)
        out = looped if len(looped) < len(out) else shorter
    return out


def names_object(task: Task) -> Callable[[str], bool]:
    """Whether a feature's name names one of the task's objects (``a0=l57``,
    ``a.0=navigate:l57``): a problem larger than the training problems has objects the model
    never saw, which says nothing of whether it knows the domain."""
    objects = frozenset(task.objects)

    def check(name: str) -> bool:
        _, _, value = name.partition("=")
        return any(part in objects for part in _PARTS.split(value))
    return check


_PARTS = re.compile(r"[:, ()]+")


def unsure(model: LabelModel, task: Task, items: Sequence[dict], min_accuracy: float
           ) -> tuple[str | None, float]:
    """``(why the model is not to be trusted or None, the share of unseen features)``
    for a plan's ``items``: a cross-validated accuracy below ``min_accuracy``, or more than
    :data:`MAX_UNSEEN` of the plan's features (those that name no object) never seen in
    training."""
    unseen = model.unseen(items, names_object(task))
    accuracy = model.cv_accuracy_
    if accuracy is not None and accuracy < min_accuracy:
        return (f"the model's cross-validated accuracy {accuracy:.3f} is below "
                f"{min_accuracy:g}"), unseen
    if unseen > MAX_UNSEEN:
        return (f"{unseen:.0%} of the features of FF's plan were never seen in training: "
                "the task is outside the model's training data"), unseen
    return None, unseen
