"""A linear-chain CRF over item sequences: a thin estimator around python-crfsuite's
``Trainer``/``Tagger`` (item sequences in, label-key sequences out, the CRFsuite model kept
as bytes), with the numpy decoder of :mod:`explicable.crf.decode`.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import pycrfsuite

from explicable.crf.decode import Item, ViterbiDecoder

#: hyper-parameters used when the regularisation is not searched (or the data are too
#: few for it)
DEFAULT_C1 = 0.05
DEFAULT_C2 = 0.01
#: L-BFGS iterations of a final model (CRFsuite also stops earlier when the objective
#: improves by less than ``delta`` over 10 iterations)
MAX_ITERATIONS = 100


class SequenceCRF:
    """A linear-chain CRF trained by CRFsuite's L-BFGS.

    Items are feature dicts ``{attribute: value}`` or lists of attribute names (value 1);
    labels are strings (``LabelPair.key()``). Training is deterministic: the same
    sequences in the same order give the same model bytes.

    ``possible_transitions`` (default on) gives every label bigram a weight, so the model
    can learn that an unseen bigram is unlikely (with it off, unseen bigrams score 0, more
    than a bigram learnt to be rare). ``possible_states`` (default off) would add a weight
    for every attribute x label pair, which multiplies the model size by the alphabet size
    for little gain with L1/L2 regularisation.
    """

    def __init__(self, c1: float = DEFAULT_C1, c2: float = DEFAULT_C2,
                 max_iterations: int = MAX_ITERATIONS, possible_transitions: bool = True,
                 possible_states: bool = False, epsilon: float = 1e-5):
        self.c1 = c1
        self.c2 = c2
        self.max_iterations = max_iterations
        self.possible_transitions = possible_transitions
        self.possible_states = possible_states
        self.epsilon = epsilon
        self._model: bytes | None = None
        self._tagger: pycrfsuite.Tagger | None = None
        self._decoder: ViterbiDecoder | None = None

    def get_params(self) -> dict[str, Any]:
        """The hyper-parameters (checked, JSON-ready); :class:`ValueError` when one is
        out of range."""
        if not (isinstance(self.c1, int | float) and isinstance(self.c2, int | float)) \
                or self.c1 < 0 or self.c2 < 0:
            raise ValueError("c1 and c2 must be numbers >= 0")
        if int(self.max_iterations) < 1:
            raise ValueError("max_iterations must be >= 1")
        return {"c1": float(self.c1), "c2": float(self.c2),
                "max_iterations": int(self.max_iterations),
                "possible_transitions": bool(self.possible_transitions),
                "possible_states": bool(self.possible_states), "epsilon": float(self.epsilon)}

    def fit(self, xseqs: Sequence[Sequence[Item]], yseqs: Sequence[Sequence[str]]) -> SequenceCRF:
        """Train on item sequences and their label sequences (equal lengths)."""
        if len(xseqs) != len(yseqs):
            raise ValueError(f"{len(xseqs)} item sequences but {len(yseqs)} label sequences")
        if not xseqs:
            raise ValueError("no training sequences")
        p = self.get_params()
        trainer = pycrfsuite.Trainer(algorithm="lbfgs", verbose=False)
        trainer.set_params({
            "c1": p["c1"], "c2": p["c2"], "max_iterations": p["max_iterations"],
            "epsilon": p["epsilon"],
            "feature.possible_transitions": p["possible_transitions"],
            "feature.possible_states": p["possible_states"],
        })
        for i, (x, y) in enumerate(zip(xseqs, yseqs, strict=True)):
            if len(x) != len(y) or not y:
                raise ValueError(f"sequence {i}: {len(x)} items but {len(y)} labels"
                                 if len(x) != len(y) else f"sequence {i} is empty")
            trainer.append(x if isinstance(x, pycrfsuite.ItemSequence)
                           else pycrfsuite.ItemSequence(x), list(y))
        with tempfile.TemporaryDirectory(prefix="explicable-crf-") as tmp:
            path = os.path.join(tmp, "model.crfsuite")
            trainer.train(path)
            data = Path(path).read_bytes()
        self._set_model(data)
        return self

    def _set_model(self, data: bytes) -> None:
        decoder = ViterbiDecoder.from_model_bytes(data)   # checks the bytes first
        tagger = pycrfsuite.Tagger()
        tagger.open_inmemory(data)   # CRFsuite may read ``data`` in place: keep it alive
        self._model, self._tagger, self._decoder = data, tagger, decoder

    def _require(self) -> None:
        if self._model is None:
            raise RuntimeError("the CRF is not trained yet")

    @property
    def labels_(self) -> tuple[str, ...]:
        """The label alphabet in CRFsuite's id order."""
        self._require()
        return self._decoder.labels  # type: ignore[union-attr]

    @property
    def decoder_(self) -> ViterbiDecoder:
        """The numpy Viterbi decoder of this model."""
        self._require()
        return self._decoder  # type: ignore[return-value]

    @property
    def tagger_(self) -> pycrfsuite.Tagger:
        """CRFsuite's own tagger of this model."""
        self._require()
        return self._tagger  # type: ignore[return-value]

    def predict_single(self, xseq: Sequence[Item]) -> list[str]:
        """The Viterbi labels of one item sequence (CRFsuite's own tagger)."""
        self._require()
        return list(self._tagger.tag(xseq))  # type: ignore[union-attr]

    def predict(self, xseqs: Iterable[Sequence[Item]]) -> list[list[str]]:
        """The Viterbi labels of each item sequence."""
        return [self.predict_single(x) for x in xseqs]

    def to_bytes(self) -> bytes:
        """The CRFsuite model file's bytes."""
        self._require()
        return self._model  # type: ignore[return-value]

    @classmethod
    def from_bytes(cls, data: bytes, **params: Any) -> SequenceCRF:
        """A trained CRF from model bytes; :class:`ModelFormatError` when they are not a
        CRFsuite model."""
        crf = cls(**params)
        crf.get_params()  # checks them
        crf._set_model(bytes(data))
        return crf
