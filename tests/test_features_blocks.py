"""Blocks records take their features from a shared template task; the items must equal
those of grounding each record's own problem."""

from __future__ import annotations

import dataclasses
import random

from explicable.datasets import blocks as dataset
from explicable.features import extract_sequence


def test_template_features_equal_direct_grounding():
    records = dataset.generate("test", 0)
    records += random.Random(0).sample(dataset.generate("train", 0), 12)
    for r in records:
        assert extract_sequence(r) == extract_sequence(dataclasses.replace(r, scenario=None))
