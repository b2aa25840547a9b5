"""History features (``history``): what the previous actions looked like, so the linear
CRF can express rules that look back -- "an unexplained action right after an explained
one keeps its label" (forgiveness), "the task last progressed on".

Unlike the other extractors it works on the items the others built (:meth:`History.window`,
run by the featurizer after them); per item ``a_i`` (``i >= 1``):

* ``p1:<key>`` -- the previous item's features of the keys in :data:`KEYS` (the action's
  name, the progress signs, the approached and aimed targets, the geometry's and the goal
  groups' nearest), ``p1:START`` after ``a_0``;
* ``run=0..3`` -- how many actions in a row before this one made no progress (the progress
  sign is ``h*=`` where the exact distance exists, else ``ff=``; ``3`` is 3 or more);
* ``lp:<key>`` -- the ``appr=``/``geo:appr=``/``tfell=`` features of the last action that
  made progress;
* conjunctions ``w:<sign>|p1:…``, ``w:<sign>|run=…`` and ``w:<sign>|lp:…`` of this action's
  progress sign with each of them.

In planning (FF-EXPD's single steps) there is no history: the extractor gives no features
there, so a model trained with it labels FF-EXPD's steps without them.
"""

from __future__ import annotations

from collections.abc import Sequence

from explicable.features.base import FeatureContext, Features

#: the key prefixes copied from the previous item
KEYS = ("a=", "h*=", "ff=", "appr=", "apprN=", "aim=", "near1=", "geo:appr=", "geo:near1=",
        "tfell=", "tnear1=")
#: the key prefixes of the last progressing action that are kept
LAST = ("appr=", "geo:appr=", "tfell=", "aim=")


def _sign(item: Features) -> str:
    for k in item:
        if k.startswith("h*="):
            return k
    for k in item:
        if k.startswith("ff="):
            return k
    return "none"


class History:
    """The ``history`` extractor (module docstring)."""

    name = "history"
    needs_state = True

    def extract(self, context: FeatureContext) -> list[Features]:
        return [{} for _ in range(len(context.states))]

    def window(self, items: Sequence[Features]) -> None:
        """Add the history features to ``items`` (in place; every item but ``a_0``)."""
        prev_keys: list[str] = ["START"]
        last: list[str] = []
        run = 0
        for i in range(1, len(items)):
            item = items[i]
            sign = _sign(item)
            extra: Features = {}
            for k in prev_keys:
                extra["p1:" + k] = 1.0
                extra[f"w:{sign}|p1:{k}"] = 1.0
            r = f"run={min(run, 3)}"
            extra[r] = 1.0
            extra[f"w:{sign}|{r}"] = 1.0
            for k in last:
                extra["lp:" + k] = 1.0
                extra[f"w:{sign}|lp:{k}"] = 1.0
            prev_keys = [k for k in item if k.startswith(KEYS)]
            if sign.endswith("=dec"):
                run = 0
                last = [k for k in item if k.startswith(LAST)]
            else:
                run += 1
            item.update(extra)
