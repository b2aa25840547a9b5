"""Observer specifications: which rule a simulated annotator labels by, parsed from
``NAME[:key=value,...]`` (``explicable relabel --observer``).

An observer departs from the spec's simulated human (spec 3.2-3.4) along a few axes, each
a field of :class:`ObserverSpec`:

* ``judge`` -- how progress is judged: ``exact`` (the spec: the optimal distance to the
  public goal falls) or ``greedy`` (no optimal cost-to-go: on the rover, the length of the
  nearest-target-first tour; on the blocks and E7 domains, the length of FF's relaxed plan
  ``h^FF`` in the human's model);
* ``metric`` -- how distance on the map is perceived (rover): ``grid`` (Manhattan, the
  spec) or ``line`` (straight-line, Euclidean) for which target an action approaches and
  which task is nearest;
* ``order`` -- task priorities, highest first: the observer expects the highest-priority
  open task to be served; a move towards another task is not explained, and the next
  label is the highest-priority task still open;
* ``patience`` -- forgiveness of hesitation: up to this many consecutive unexplained
  actions right after an explained one keep the previous label pair;
* ``temperature`` -- a noisy (Boltzmann) observer: where the spec picks the nearest task,
  it draws a task with probability proportional to ``exp(-(d - d_min) / temperature)``,
  so its mistakes grow where tasks are at similar distances (ambiguity); 0 is exact;
* ``merge`` -- a coarser task vocabulary: new task -> the domain tasks it joins (rover:
  ``DELIVER`` for ``COLLECT`` and ``STORE``); nearest and tie rules work on the merged
  tasks.

The named presets (:data:`PRESETS`) set one axis each; ``population`` is a crowd of
annotators with individual parameters (:mod:`.population`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from explicable.errors import InputError

JUDGES = ("exact", "greedy")
METRICS = ("grid", "line")

#: the observers by name: what each changes against the spec's human
PRESETS: dict[str, str] = {
    "spec": "the spec's simulated human (spec 3.2-3.4)",
    "line": "straight-line (Euclidean) distances on the map (rover)",
    "greedy": "progress by a greedy estimate, not the optimal cost-to-go",
    "priority": "task priorities: expects the highest-priority open task first",
    "forgiving": "forgives one hesitation after an explained action",
    "boltzmann": "a noisy observer: nearest task drawn by a Boltzmann choice",
    "coarse": "a coarser task vocabulary (rover: DELIVER = COLLECT + STORE)",
    "population": "a crowd of annotators, each with a rule and parameters of its own",
}

#: the default coarse vocabularies per domain (new task -> old tasks)
COARSE: dict[str, tuple[tuple[str, tuple[str, ...]], ...]] = {
    "rover": (("DELIVER", ("COLLECT", "STORE")),),
    "household": (("WORK", ("CLEAN", "DELIVER")),),
    "warehouse": (("WORK", ("SHIP", "STOW")),),
    "building": (("WORK", ("CHECK", "DELIVER")),),
    "blocks": (),
}

#: the default priorities (highest first) per domain
ORDER: dict[str, tuple[str, ...]] = {
    "rover": ("OBSERVE", "COLLECT", "STORE"),
    "household": ("CLEAN", "DELIVER"),
    "warehouse": ("STOW", "SHIP"),
    "building": ("CHECK", "DELIVER"),
    "blocks": ("BUILD",),
}

#: the default population: its size and the kinds its people are drawn from
POPULATION_SIZE = 12
POPULATION_KINDS = ("spec", "line", "greedy", "priority", "forgiving", "boltzmann")


@dataclass(frozen=True)
class ObserverSpec:
    """One annotator's rule (module docstring); the defaults are the spec's human."""

    name: str = "spec"
    judge: str = "exact"
    metric: str = "grid"
    order: tuple[str, ...] | None = None
    patience: int = 0
    temperature: float = 0.0
    merge: tuple[tuple[str, tuple[str, ...]], ...] | None = None
    #: population only: how many people, and the kinds they are drawn from
    size: int = POPULATION_SIZE
    kinds: tuple[str, ...] = field(default=POPULATION_KINDS)

    @property
    def deterministic(self) -> bool:
        """Whether the same plan always gets the same labels from every annotator."""
        return self.temperature == 0 and self.name != "population"

    def for_domain(self, domain: str) -> ObserverSpec:
        """The spec with the domain's default order/vocabulary filled in (priority and
        coarse presets); :class:`InputError` where the rule needs what the domain lacks."""
        if self.metric == "line" and domain != "rover":
            raise InputError(f"observer {self.name!r}: straight-line distances need a "
                             f"domain with coordinates (rover), not {domain!r}")
        out = self
        if out.order is None and self.name == "priority":
            out = replace(out, order=ORDER.get(domain, ()))
        if out.merge is None and self.name == "coarse":
            out = replace(out, merge=COARSE.get(domain, ()))
        return out

    def describe(self) -> str:
        """The spec as text that :func:`parse` reads back."""
        if self.name == "population":
            return f"population:size={self.size},kinds={'+'.join(self.kinds)}"
        parts = []
        if self.judge != "exact":
            parts.append(f"judge={self.judge}")
        if self.metric != "grid":
            parts.append(f"metric={self.metric}")
        if self.order:
            parts.append("order=" + ">".join(self.order))
        if self.patience:
            parts.append(f"patience={self.patience}")
        if self.temperature:
            parts.append(f"temperature={self.temperature:g}")
        if self.merge:
            parts.append("merge=" + "/".join(f"{k}={'+'.join(v)}" for k, v in self.merge))
        return self.name + (":" + ",".join(parts) if parts else "")


def _preset(name: str) -> ObserverSpec:
    if name == "spec":
        return ObserverSpec()
    if name == "line":
        return ObserverSpec(name, metric="line")
    if name == "greedy":
        return ObserverSpec(name, judge="greedy")
    if name == "priority":
        return ObserverSpec(name)
    if name == "forgiving":
        return ObserverSpec(name, patience=1)
    if name == "boltzmann":
        return ObserverSpec(name, temperature=1.0)
    if name == "coarse":
        return ObserverSpec(name)
    if name == "population":
        return ObserverSpec(name)
    raise InputError(f"unknown observer {name!r} (known: {', '.join(PRESETS)})")


def _tasks(text: str, what: str) -> tuple[str, ...]:
    names = tuple(t.strip() for t in text.replace(">", "/").replace("+", "/").split("/"))
    if not names or not all(names) or len(set(names)) != len(names):
        raise InputError(f"observer: {what} {text!r} must name distinct tasks")
    return names


def parse(text: str) -> ObserverSpec:
    """``NAME`` or ``NAME:key=value,...`` (keys: judge, metric, order, patience,
    temperature, merge; population: size, kinds); :class:`InputError` for a bad one."""
    name, _, rest = text.strip().partition(":")
    spec = _preset(name.strip())
    for item in filter(None, (p.strip() for p in rest.split(","))):
        key, eq, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if not eq or not value:
            raise InputError(f"observer {text!r}: expected key=value, not {item!r}")
        try:
            if key == "judge":
                if value not in JUDGES:
                    raise InputError(f"judge must be one of {', '.join(JUDGES)}")
                spec = replace(spec, judge=value)
            elif key == "metric":
                if value not in METRICS:
                    raise InputError(f"metric must be one of {', '.join(METRICS)}")
                spec = replace(spec, metric=value)
            elif key == "order":
                spec = replace(spec, order=_tasks(value, "order"))
            elif key == "patience":
                n = int(value)
                if n < 0:
                    raise ValueError
                spec = replace(spec, patience=n)
            elif key == "temperature":
                t = float(value)
                if not math.isfinite(t) or t < 0:
                    raise ValueError
                spec = replace(spec, temperature=t)
            elif key == "merge":
                groups = []
                for g in value.split("/"):
                    new, eq2, old = g.partition("=")
                    if not eq2:
                        raise InputError(f"merge {g!r}: expected NEW=OLD+OLD")
                    groups.append((new.strip(), _tasks(old, "merge")))
                spec = replace(spec, merge=tuple(groups))
            elif key == "size" and spec.name == "population":
                n = int(value)
                if n < 1:
                    raise ValueError
                spec = replace(spec, size=n)
            elif key == "kinds" and spec.name == "population":
                kinds = _tasks(value, "kinds")
                for k in kinds:
                    if k not in PRESETS or k == "population":
                        raise InputError(f"unknown kind {k!r}")
                spec = replace(spec, kinds=kinds)
            else:
                raise InputError(f"unknown key {key!r}")
        except ValueError:
            raise InputError(f"observer {text!r}: bad value for {key}: {value!r}") from None
        except InputError as exc:
            if exc.message.startswith("observer"):
                raise
            raise InputError(f"observer {text!r}: {exc.message}") from None
    return spec
