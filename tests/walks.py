"""A random walk through a task's states, shared by the tests of the exact tables and the
features."""

from __future__ import annotations

import random

from explicable.model.task import Task


def random_walk(task: Task, rng: random.Random, steps: int) -> list[int]:
    """The initial state and the states after ``steps`` random applicable operators."""
    s = task.init
    out = [s]
    for _ in range(steps):
        s = task.apply(s, rng.choice(list(task.applicable(s))))
        out.append(s)
    return out
