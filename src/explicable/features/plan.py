"""The paper's plan features (spec section 4).

* :class:`ActionFeatures` (``plan.action``, state-free): the action's name, each argument
  with its position, and each name+argument combination; ``a_0`` gets ``START``; the last
  action of a sequence gets ``END``.
* :class:`StateFeatures` (``plan.state``, needs a state): the fluent atoms true in the state
  after ``a_0 … a_i`` (for ``a_0``, the initial state).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from explicable.features.base import FeatureContext, Features, Slot
from explicable.model.task import Task


def _atom_features(task: Task) -> tuple[int, dict[int, str]]:
    names: dict[int, str] = {}
    mask = 0
    for bit, name in task.atom_bits:
        names[bit] = "s=" + name
        mask |= bit
    return mask, names


#: the bits of each byte value as floats, lowest first: a state's 0/1 row of atoms from its
#: bytes in one gather (``np.dot`` of it with the rows per bit gives the same sums as
#: ``np.unpackbits(...) @ rows``, in a third of the time: the same BLAS product without
#: the cast and the ufunc machinery)
_BYTE_BITS = np.unpackbits(np.arange(256, dtype=np.uint8)[:, None], axis=1,
                           bitorder="little").astype(np.float64)

#: ``plan.action``'s items by operator index
ACTION_ITEMS: Slot[dict[int, Features]] = Slot("plan.action items", lambda task: {},
                                               per_operators=True)
#: ``plan.state``'s mask of the fluent atoms and each atom bit's feature name
STATE_ATOMS: Slot[tuple[int, dict[int, str]]] = Slot("plan.state atoms", _atom_features,
                                                     per_operators=True)
#: ``plan.state``'s label-score tables, by decoder: (decoder, rows per bit, mask, bytes,
#: the scores of the states seen)
STATE_ROWS: Slot[dict[int, tuple[Any, Any, int, int, dict[int, Any]]]] = Slot(
    "plan.state rows", lambda task: {})


class ActionFeatures:
    """``a=navigate``, ``a0=l1``, ``a.0=navigate:l1``, …; ``START`` for ``a_0``."""

    name = "plan.action"
    needs_state = False

    def __init__(self) -> None:
        self._memo: dict[str, Features] = {}

    def describe(self, op_name: str) -> Features:
        """The features of one ground action (memoised by name)."""
        f = self._memo.get(op_name)
        if f is None:
            parts = op_name[1:-1].split()
            schema, args = parts[0], parts[1:]
            f = {"a=" + schema: 1.0}
            for k, arg in enumerate(args):
                f[f"a{k}={arg}"] = 1.0
                f[f"a.{k}={schema}:{arg}"] = 1.0
            if len(self._memo) < 100_000:
                self._memo[op_name] = f
        return f

    def step_scores(self, context: FeatureContext, decoder: Any) -> Any:
        """The label scores of one action's features (not a plan's last), by name."""
        name = context.ops[0].name
        key = (self.name, name)
        got = decoder.memo.get(key)
        if got is None:
            got = decoder.memo[key] = decoder.item_scores(self.describe(name))
        return got

    def extract(self, context: FeatureContext) -> list[Features]:
        # by operator index, kept with the task (shared by its problems)
        memo = context.cache.get(ACTION_ITEMS)
        items: list[Features] = [{"START": 1.0}]
        for op in context.ops:
            f = memo.get(op.index)
            if f is None:
                f = memo[op.index] = self.describe(op.name)
            items.append(dict(f))
        if context.ops:
            items[-1]["END"] = 1.0
        return items


class StateFeatures:
    """``s=(at l1)``, … -- the atoms true after the action."""

    name = "plan.state"
    needs_state = True

    @staticmethod
    def _atoms(context: FeatureContext) -> tuple[int, dict[int, str]]:
        """The mask of the task's fluent atoms and each one's feature (kept with the task)."""
        return context.cache.get(STATE_ATOMS)

    def step_scores(self, context: FeatureContext, decoder: Any) -> Any:
        """The label scores of the atoms true after one action: the sum of each atom's
        scores (a table per task and decoder, kept with the task, as are the sums of the
        states seen)."""
        tables = context.cache.get(STATE_ROWS)
        got = tables.get(id(decoder))
        if got is None or got[0] is not decoder:
            mask, names = self._atoms(context)
            n_bytes = (max(mask.bit_length(), 1) + 7) // 8
            # one row per bit of a state (zeros for the bits that are not atoms)
            rows = np.zeros((8 * n_bytes, decoder.n_labels))
            bits = list(names)
            rows[[b.bit_length() - 1 for b in bits]] = decoder.attribute_rows(
                names[b] for b in bits)
            got = tables[id(decoder)] = (decoder, rows, mask, n_bytes, {})
        _, rows, mask, n_bytes, seen = got
        true = context.states[-1] & mask
        out = seen.get(true)  # states recur: reached from several others
        if out is None:
            flags = _BYTE_BITS.take(np.frombuffer(true.to_bytes(n_bytes, "little"), np.uint8),
                                    axis=0).ravel()
            out = np.dot(flags, rows)
            if len(seen) > 100_000:
                seen.clear()
            seen[true] = out
        return out

    def extract(self, context: FeatureContext) -> list[Features]:
        mask, names = self._atoms(context)
        items: list[Features] = []
        for state in context.states:
            true = state & mask
            f: Features = {}
            while true:  # ascending, as the atoms are listed
                low = true & -true
                f[names[low]] = 1.0
                true ^= low
            items.append(f)
        return items
