"""The per-task caches of feature extraction: one :class:`~explicable.features.base.TaskCache`
per operator tuple (:func:`task_cache`), and clearing them (for benchmarks and tests)."""

from __future__ import annotations

from explicable.features import grounding
from explicable.features.base import TaskCache
from explicable.features.progress import GOAL_MODELS
from explicable.heuristics import index as relaxation_index_cache
from explicable.model.task import Task

_TASK_CACHES: dict[int, TaskCache] = {}


def clear_caches(problems_only: bool = False) -> None:
    """Forget the cached tasks and feature precomputation. With ``problems_only``, keep
    what depends only on a task's operators (shared by every problem of a template, like
    the template task itself) and forget everything that depends on a problem's initial
    state or goal: the state of the process when it meets a new problem of a known grid
    (for benchmarks and tests)."""
    grounding.clear()
    if not problems_only:
        _TASK_CACHES.clear()
        relaxation_index_cache.clear()
        return
    for cache in _TASK_CACHES.values():
        cache.clear_problems()


def clear_state_caches() -> None:
    """Forget the per-state summaries of the progress features but keep the per-task and
    per-goal precomputation (relevance analysis, exact distances): the state of the process
    when it meets a new plan of a known task (for benchmarks)."""
    for cache in _TASK_CACHES.values():
        if GOAL_MODELS in cache:
            for gm in cache.get(GOAL_MODELS).values():
                gm.cache.clear()


def task_cache(task: Task) -> TaskCache:
    """The :class:`~explicable.features.base.TaskCache` of ``task``: it lives as long as
    the task's operators (shared by tasks that differ only in init/goal, e.g. all rover
    scenarios of one grid)."""
    key = id(task.operators)
    cache = _TASK_CACHES.get(key)
    if cache is None or cache.task.operators is not task.operators:
        if len(_TASK_CACHES) > 256:
            _TASK_CACHES.clear()
        cache = _TASK_CACHES[key] = TaskCache(task)
    return cache
