"""Populations of annotators: people with a rule and parameters of their own.

Person ``j`` of a population with seed ``S`` is drawn once from
``random.Random("explicable-observers/person/S/j")``: a kind from the population's
``kinds`` (those the domain supports; ``line`` needs the rover's coordinates), and its
parameters -- ``priority``: a random order of the domain's tasks; ``forgiving``: a
patience of 1 or 2; ``boltzmann``: a temperature uniform in ``[0.3, 1.5]``. The same
person labels every plan it is given by the same rule.
"""

from __future__ import annotations

import random
from dataclasses import replace

from .spec import ObserverSpec, parse

#: the temperature range of a population's noisy people
TEMPERATURES = (0.3, 1.5)


def kinds_for(spec: ObserverSpec, domain: str) -> tuple[str, ...]:
    """The population's kinds that ``domain`` supports."""
    return tuple(k for k in spec.kinds if not (k == "line" and domain != "rover"))


def person(spec: ObserverSpec, j: int, seed: int, domain: str,
           tasks: tuple[str, ...]) -> ObserverSpec:
    """Person ``j`` of the population ``spec`` (module docstring)."""
    rng = random.Random(f"explicable-observers/person/{seed}/{j}")
    kinds = kinds_for(spec, domain) or ("spec",)
    kind = rng.choice(sorted(kinds))
    out = parse(kind)
    if kind == "priority":
        order = list(tasks)
        rng.shuffle(order)
        out = replace(out, order=tuple(order))
    elif kind == "forgiving":
        out = replace(out, patience=rng.randint(1, 2))
    elif kind == "boltzmann":
        out = replace(out, temperature=round(rng.uniform(*TEMPERATURES), 3))
    return out.for_domain(domain)


def assignment(spec: ObserverSpec, plan_id: str, annotators: int, seed: int) -> list[int]:
    """Which people label a plan: ``annotators`` distinct ones (with replacement beyond
    the population's size), drawn per plan."""
    rng = random.Random(f"explicable-observers/assign/{seed}/{plan_id}")
    if annotators <= spec.size:
        return rng.sample(range(spec.size), annotators)
    return [rng.randrange(spec.size) for _ in range(annotators)]
