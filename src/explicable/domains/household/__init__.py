"""A household service robot fetching and delivering objects between rooms, with hidden
errands (E7): :mod:`.scenario` (generator, tasks), :mod:`.render` (drawing)."""

from explicable.domains.household.scenario import (
    COSTS,
    DOMAIN_FILE,
    HUMAN_DOMAIN_FILE,
    MAX_HIDDEN,
    PDDL_NAME,
    TASK_OF,
    TASKS,
    generate_scenario,
)

__all__ = ["COSTS", "DOMAIN_FILE", "HUMAN_DOMAIN_FILE", "MAX_HIDDEN", "PDDL_NAME", "TASKS",
           "TASK_OF", "generate_scenario"]
