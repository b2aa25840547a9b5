"""The feature-extractor protocol and the registry of extractors (spec section 4).

An *extractor* turns a plan into one feature dict per item ``a_0 … a_N``:

* ``name: str`` -- a short unique name; it prefixes nothing by itself, but every feature an
  extractor emits should start with its own prefix (``plan.action`` emits ``a=…``, a user's
  extractor ``robot.motion`` might emit ``motion:…``) so features of two extractors never
  collide.
* ``needs_state: bool`` -- whether it reads :attr:`FeatureContext.states`. Actions of a
  relaxed-plan suffix (FF-EXPD, spec section 6) have no state; for them only the extractors
  with ``needs_state = False`` run.
* ``extract(context: FeatureContext) -> list[dict[str, float]]`` -- exactly
  ``len(context.ops) + 1`` dicts (item 0 is the null action ``a_0``). Feature values are
  floats; an indicator feature has value ``1.0``.

Extractors are registered by name with :func:`register_extractor` (a factory taking no
arguments, so a model file that names the extractor can rebuild it) and grouped in
*families* (:data:`FAMILIES`): ``plan`` and ``progress`` are built in; ``action`` and
``interaction`` start empty and hold the user's plug-ins for the robot's motion and for the
human's position (nothing in the built-in domains needs them). A feature configuration
(:class:`explicable.features.FeatureConfig`) names families or single extractors.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Generic, Protocol, TypeVar, runtime_checkable

from explicable.model.task import Operator, Task

#: one item's features
Features = dict[str, float]

T = TypeVar("T")


@dataclass(frozen=True, eq=False)
class Slot(Generic[T]):
    """One typed entry of a :class:`TaskCache`, declared once by the module that owns it
    (a module-level constant; the slot object itself is the key). ``make(task)`` builds
    the entry on first use; ``per_operators``: it depends only on the task's operators and
    facts, not on its initial state or goal, so :meth:`TaskCache.clear_problems` keeps it."""

    name: str
    make: Callable[[Task], T]
    per_operators: bool = False


class TaskCache:
    """What feature extraction keeps per grounded task between plans: one cache per
    operator tuple, shared by the tasks that differ only in their initial state or goal
    (e.g. all rover scenarios of a grid). Entries are reached through their owner's
    :class:`Slot`, never by a shared string key."""

    __slots__ = ("_entries", "task")

    def __init__(self, task: Task):
        #: the first task seen with these operators (what :attr:`Slot.make` gets)
        self.task = task
        self._entries: dict[Slot[Any], Any] = {}

    def get(self, slot: Slot[T]) -> T:
        """The entry of ``slot`` (built by ``slot.make`` on first use)."""
        try:
            return self._entries[slot]
        except KeyError:
            got = self._entries[slot] = slot.make(self.task)
            return got

    def __contains__(self, slot: Slot[Any]) -> bool:
        return slot in self._entries

    def clear_problems(self) -> None:
        """Forget the entries that depend on a problem (keep the ``per_operators`` ones)."""
        for slot in [s for s in self._entries if not s.per_operators]:
            del self._entries[slot]


@dataclass
class FeatureContext:
    """Everything an extractor may look at for one plan.

    ``ops[i - 1]`` is action ``a_i`` (``i = 1..N``); ``states[i]`` is the state after
    ``a_i`` (``states[0]`` the initial state) and exists only for the first ``len(states)``
    items -- the rest (a relaxed-plan suffix) have no state. ``goal`` is the public goal
    (bit set over ``task.facts``), ``cache`` the task's :class:`TaskCache` where extractors
    keep precomputed data between plans (each in a :class:`Slot` of its own), ``record``
    the dataset record when there is one.
    """

    task: Task
    goal: int
    ops: Sequence[Operator]
    states: Sequence[int]
    cache: TaskCache = field(default=None)  # type: ignore[assignment]
    record: Any = None

    def __post_init__(self) -> None:
        if self.cache is None:
            self.cache = TaskCache(self.task)

    @property
    def n_items(self) -> int:
        """``N + 1``."""
        return len(self.ops) + 1


@runtime_checkable
class Extractor(Protocol):
    """The plug-in protocol (see the module docstring)."""

    name: str
    needs_state: bool

    def extract(self, context: FeatureContext) -> list[Features]:
        """One feature dict per item ``a_0 … a_N``."""
        ...


_REGISTRY: dict[str, Callable[[], Extractor]] = {}

#: family name -> extractor names, in order
FAMILIES: dict[str, list[str]] = {"plan": [], "progress": [], "action": [], "interaction": []}


def register_extractor(name: str, factory: Callable[[], Extractor],
                       family: str | None = None) -> None:
    """Make ``factory()`` available under ``name`` (and in ``family``, which is created if
    new). Registering a name again replaces it."""
    if not name or "," in name:
        raise ValueError(f"invalid extractor name {name!r}")
    _REGISTRY[name] = factory
    if family is not None:
        members = FAMILIES.setdefault(family, [])
        if name not in members:
            members.append(name)


def get_extractor(name: str) -> Extractor:
    """A new instance of the extractor registered as ``name`` (KeyError if unknown)."""
    return _REGISTRY[name]()


def registered() -> list[str]:
    """The registered extractor names, sorted."""
    return sorted(_REGISTRY)


def check_items(extractor: Extractor, items: Sequence[Features], n_items: int) -> None:
    """:class:`ValueError` unless an extractor returned one dict per item."""
    if len(items) != n_items:
        raise ValueError(f"feature extractor {extractor.name!r} returned {len(items)} "
                         f"items for {n_items}")
