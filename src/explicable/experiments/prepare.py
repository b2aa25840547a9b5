"""The preparations several experiments share: the rover model (E2-E5), the blocks model
and the blocks test problems (E6).

Each is a function of the run's :class:`~explicable.experiments.runner.Settings` with its
own seed stream, so its value does not depend on which experiments run or in what order.
Models are returned as :class:`~explicable.experiments.common.ModelRef` (the run saves
them under ``DIR/models/``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from explicable.crf.estimator import LabelModel
from explicable.datasets import blocks, rover
from explicable.experiments.common import FEATURES, ModelRef
from explicable.experiments.e1 import train_model as e1_train
from explicable.experiments.protocol import Preparation
from explicable.experiments.runner import Settings, task_seed
from explicable.labels.records import Record


def train_model(records: Sequence[Record], seed: int, cv: bool = True) -> LabelModel:
    """A :class:`~explicable.crf.estimator.LabelModel` fitted on ``records`` the way E1
    trains (with the state-free tail augmentation FF-EXPD's relaxed-plan suffixes need)."""
    return e1_train(list(records), ",".join(FEATURES), seed, cv=cv)


def rover_model(settings: Settings) -> ModelRef:
    """The E2-E5 model: trained on ``model_train`` generated rover plans."""
    sz = settings.sizes
    seed = task_seed(settings.seed, "rover-model", 0)
    records = rover.generate(sz.model_train, max_hidden=sz.model_max_hidden, min_hidden=1,
                             seed=seed)
    return ModelRef.from_model(train_model(records, seed, sz.cv))


def blocks_model(settings: Settings) -> ModelRef:
    """The E6 model: trained on (an evenly spread subset of) the blocks training set."""
    sz = settings.sizes
    records = blocks.generate("train", settings.seed)
    if sz.blocks_train is not None and sz.blocks_train < len(records):
        # the records are the renamed copies of each base plan in turn, so an evenly spread
        # subset keeps every base plan once it is at least as large as their number
        step = len(records) / sz.blocks_train
        records = [records[int(i * step)] for i in range(sz.blocks_train)]
    return ModelRef.from_model(train_model(records, task_seed(settings.seed, "blocks-model", 0),
                                           sz.cv))


def blocks_problems(settings: Settings) -> list[Any]:
    """The blocks test problems of E6 (the first ``e6_problems`` of the 8)."""
    probs = blocks.test_problems(settings.seed)
    n = settings.sizes.e6_problems
    return probs if n is None else probs[:n]


#: the shared preparations, longest first (so two workers balance well)
SHARED: dict[str, Preparation] = {"blocks problems": blocks_problems,
                                  "blocks model": blocks_model, "rover model": rover_model}
