"""unified-planning engines of the toolkit (``pip install explicable[up]``).

One call makes them known to UP's engine factory::

    import explicable.up
    explicable.up.register()

    from unified_planning.shortcuts import OneshotPlanner
    with OneshotPlanner(name="explicable-ff") as planner:
        result = planner.solve(problem)

The engines (:mod:`explicable.up.engines`): ``explicable-ff`` and ``explicable-ff-expd``
(``OneshotPlanner``), ``explicable-kstar`` (``AnytimePlanner``: the k cheapest plans) and
``explicable-validator`` (``PlanValidator``). This package stands apart: it uses the
toolkit's stages, and nothing in the toolkit imports it.
"""

from __future__ import annotations

try:
    import unified_planning  # noqa: F401
except ImportError as exc:  # the optional extra is missing
    raise ImportError("explicable.up needs unified-planning: pip install "
                      "'explicable[up]'") from exc

from unified_planning.environment import Environment, get_environment

from explicable.up.engines import ENGINES

__all__ = ["ENGINES", "NEEDS_PARAMS", "register"]

#: the engines that need parameters (a model; K*'s k): UP chooses them by name only, never
#: by problem kind
NEEDS_PARAMS = ("explicable-ff-expd", "explicable-kstar")


def register(environment: Environment | None = None) -> list[str]:
    """Add the toolkit's engines to the factory of ``environment`` (default: UP's global
    one) and return their names; a second call changes nothing. ``explicable-ff`` and the
    validator join the end of the factory's preference list (UP's own choice by problem
    kind comes first); the engines that need parameters are chosen by name only."""
    factory = (environment or get_environment()).factory
    for name, cls in ENGINES.items():
        if name not in factory.engines:
            factory.add_engine(name, cls.__module__, cls.__name__)
    factory.preference_list = [
        n for n in factory.preference_list
        if not any(n == x or n.endswith(f"[{x}]") for x in NEEDS_PARAMS)]
    return list(ENGINES)
