"""An office building with stairs and a lift, whose costs the human sees differently
(E7): :mod:`.scenario` (generator, tasks), :mod:`.render` (drawing)."""

from explicable.domains.building.scenario import (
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
