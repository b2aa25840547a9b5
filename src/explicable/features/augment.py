"""The CRF's training augmentation: copies of each plan whose last actions carry only the
state-free features, so the model learns to label FF-EXPD's relaxed-plan completions."""

from __future__ import annotations

import random
import zlib
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from explicable.features.base import Features
from explicable.features.config import DEFAULT, FeatureConfig
from explicable.features.featurizer import featurizer_for, resolve_plan
from explicable.features.grounding import ground_record


def tail_augmenter(config: str | Sequence[str] | FeatureConfig = DEFAULT, copies: int = 1,
                   seed: int = 0, base_dir: str | Path | None = None
                   ) -> Callable[[Any, Sequence[Features], Sequence[Any]],
                                 Iterator[tuple[list[Features], list[Any]]]]:
    """The training hook of ``LabelModel.fit(records, augment=...)``: for each record,
    ``copies`` extra sequences whose last ``k`` actions (``k`` uniform in ``1..N``, seeded by
    ``seed`` and the record id) carry only the state-free features, with the record's own
    labels."""
    cfg = FeatureConfig.parse(config)

    def augment(record: Any, items: Sequence[Features], labels: Sequence[Any]
                ) -> Iterator[tuple[list[Features], list[Any]]]:
        n = len(items) - 1
        if n < 1 or copies < 1:
            return
        rng = random.Random(seed * 1_000_003 + zlib.crc32(record.id.encode("utf-8")))
        task, goal = ground_record(record, base_dir)
        fz = featurizer_for(task, goal, cfg)
        ops = resolve_plan(task, record)
        free = fz.suffix(ops)
        for _ in range(copies):
            k = rng.randint(1, n)
            yield list(items[: n + 1 - k]) + free[n - k:], list(labels)

    return augment
