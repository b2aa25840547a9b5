"""Feature extraction for the CRF (spec section 4).

A plan ``a_0 … a_N`` becomes ``N + 1`` feature dicts (``{attribute: value}``, the item
format of python-crfsuite). Which extractors run is a :class:`FeatureConfig` -- a list of
families (``plan``, ``progress``, ``action``, ``interaction``) or single extractor names,
written ``"plan,progress"`` and stored in the model file.

Entry points:

* :func:`extract_sequence` -- the items of a dataset record (grounds it, cached);
* :class:`Featurizer` -- the items of any operator sequence of a grounded task, including
  the incremental ``first``/``step`` and the state-free :meth:`Featurizer.suffix` for the
  relaxed-plan suffix of FF-EXPD; :func:`extract_suffix` is its functional form;
* :func:`tail_augmenter` -- the CRF training hook (``LabelModel.fit(records,
  augment=...)``) that adds copies of each plan whose last ``k`` actions carry only the
  state-free features, so the model learns to label such sequences.

The package's modules: :mod:`.base` (the plug-in protocol, the registry, the typed per-task
cache), :mod:`.config`, :mod:`.grounding` (a record's task), :mod:`.cache`,
:mod:`.featurizer`, :mod:`.augment`, and the built-in extractors :mod:`.plan` and
:mod:`.progress` (with :mod:`.task_progress`, ``progress.tasks``, the exact distance to each
goal group; not in a family, E7's domains name it). This package registers the built-in extractors and gathers the public
API.
"""

from __future__ import annotations

from explicable.features.augment import tail_augmenter
from explicable.features.base import (
    FAMILIES,
    Extractor,
    FeatureContext,
    Features,
    register_extractor,
    registered,
)
from explicable.features.cache import clear_caches, clear_state_caches, task_cache
from explicable.features.config import DEFAULT, FeatureConfig
from explicable.features.featurizer import (
    NOSTATE,
    Featurizer,
    extract_sequence,
    extract_suffix,
    featurizer_for,
)
from explicable.features.geometry import GeometryFeatures
from explicable.features.grounding import ground_record
from explicable.features.groups import GoalGroups
from explicable.features.history import History
from explicable.features.plan import ActionFeatures, StateFeatures
from explicable.features.progress import ProgressFeatures
from explicable.features.task_progress import TaskProgressFeatures

#: the extractors that ``features="auto"`` adds to the base set (history last: it looks at
#: the others' items)
EXTRA_EXTRACTORS = ("geometry", "progress.groups", "history")
#: the key prefixes of the features of :data:`EXTRA_EXTRACTORS` (to drop them again)
EXTRA_PREFIXES = ("geo:", "x:geo:", "gn:", "gopen=", "gr=", "x:gn:", "x:gopen=", "x:gr=",
                  "p1:", "run=", "lp:", "w:")

__all__ = [
    "DEFAULT", "EXTRA_EXTRACTORS", "EXTRA_PREFIXES", "FAMILIES", "Extractor", "FeatureConfig", "FeatureContext", "Featurizer",
    "Features", "NOSTATE", "clear_caches", "clear_state_caches", "extract_sequence",
    "extract_suffix", "featurizer_for", "ground_record", "register_extractor", "registered",
    "tail_augmenter", "task_cache",
]

register_extractor("plan.action", ActionFeatures, "plan")
register_extractor("plan.state", StateFeatures, "plan")
register_extractor("progress", ProgressFeatures, "progress")
register_extractor("progress.relaxed", lambda: ProgressFeatures(exact=False))
register_extractor("progress.tasks", TaskProgressFeatures)
register_extractor("geometry", GeometryFeatures)
register_extractor("history", History)
register_extractor("progress.groups", GoalGroups)
