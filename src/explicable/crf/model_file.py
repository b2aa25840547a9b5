"""The model file of a :class:`~explicable.crf.estimator.LabelModel`: one JSON object
(``{"format": FORMAT, "version": VERSION, ...}``) holding the CRFsuite model (base64, with
its SHA-256), the task vocabulary, the feature configuration, the label alphabet, the
hyper-parameters and the regularisation search. The same model gives the same bytes.
"""

from __future__ import annotations

import base64
import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from explicable.crf.decode import ModelFormatError
from explicable.crf.sequence import SequenceCRF
from explicable.crf.tuning import RegularizationChoice
from explicable.errors import InputError
from explicable.fileio import atomic_write_text

#: ``{"format": FORMAT, "version": VERSION, ...}`` identifies a model file
FORMAT = "explicable-crf-model"
VERSION = 1
#: the hyper-parameters a model file holds (those of :class:`SequenceCRF`)
HYPERPARAMETERS = ("c1", "c2", "max_iterations", "possible_transitions", "possible_states",
                   "epsilon")


@dataclass(frozen=True)
class ModelFile:
    """What a model file holds (``featurizer`` is ``"explicable.features"`` or
    ``"custom"``: a custom featurizer is not saved)."""

    crf: SequenceCRF
    tasks: tuple[str, ...]
    features: str
    featurizer: str
    labels: list[str]
    regularization: RegularizationChoice | None
    seed: int
    n_sequences: int

    def to_json(self) -> dict[str, Any]:
        """The file's JSON object."""
        data = self.crf.to_bytes()
        return {
            "format": FORMAT, "version": VERSION,
            "tasks": list(self.tasks),
            "features": self.features,
            "featurizer": self.featurizer,
            "labels": self.labels,
            "hyperparameters": self.crf.get_params(),
            "cross_validation": self.regularization.to_json() if self.regularization else None,
            "seed": self.seed,
            "n_sequences": self.n_sequences,
            "crfsuite_sha256": hashlib.sha256(data).hexdigest(),
            "crfsuite_model": base64.b64encode(data).decode("ascii"),
        }


def write(path: str | Path, content: ModelFile) -> None:
    """Write a model file atomically (sorted keys: the same model gives the same bytes)."""
    atomic_write_text(path, json.dumps(content.to_json(), sort_keys=True, indent=1) + "\n")


def read(path: str | Path) -> ModelFile:
    """Read a model file; :class:`InputError` naming the file when it is not one."""
    p = Path(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise InputError("model file not found", p) from None
    except OSError as exc:
        raise InputError(f"cannot read model file: {exc.strerror or exc}", p) from None
    try:
        obj = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError):  # not JSON, or too deep/big
        raise InputError("not an explicable model file (expected JSON written by "
                         "'explicable train')", p) from None
    return parse(obj, p)


def parse(obj: Any, where: str | Path | None = None) -> ModelFile:
    """The content of a model file's JSON object; :class:`InputError` naming ``where``
    for anything malformed."""
    def bad(msg: str) -> InputError:
        return InputError(f"malformed model file: {msg}", where)

    if not isinstance(obj, dict) or obj.get("format") != FORMAT:
        raise InputError("not an explicable model file (no "
                         f"\"format\": \"{FORMAT}\")", where)
    version = obj.get("version")
    if not isinstance(version, int) or isinstance(version, bool):
        raise bad("'version' must be an integer")
    if version > VERSION:
        raise InputError(f"model file format version {version} is newer than this "
                         f"program's ({VERSION}); upgrade explicable", where)
    if version < 1:
        raise bad(f"unknown format version {version}")
    tasks, labels = obj.get("tasks"), obj.get("labels")
    if not isinstance(tasks, list) or not all(isinstance(t, str) for t in tasks):
        raise bad("'tasks' must be a list of task names")
    if not isinstance(labels, list) or not all(isinstance(t, str) for t in labels):
        raise bad("'labels' must be a list of label keys")
    features = obj.get("features")
    if not isinstance(features, str):
        raise bad("'features' must be a string")
    hp = obj.get("hyperparameters")
    if not isinstance(hp, dict):
        raise bad("'hyperparameters' must be an object")
    try:
        data = base64.b64decode(obj.get("crfsuite_model", ""), validate=True)
    except (ValueError, TypeError):
        raise bad("'crfsuite_model' is not base64") from None
    if hashlib.sha256(data).hexdigest() != obj.get("crfsuite_sha256"):
        raise bad("the CRFsuite model does not match its checksum (damaged file)")
    try:
        params = {k: hp[k] for k in HYPERPARAMETERS}
    except KeyError as exc:
        raise bad(f"hyper-parameter {exc.args[0]!r} missing") from None
    try:
        SequenceCRF(**params).get_params()
    except (ValueError, TypeError):
        raise bad(f"bad hyper-parameters {params}") from None
    try:
        crf = SequenceCRF.from_bytes(data, **params)
    except (ModelFormatError, ValueError) as exc:
        raise bad(f"bad CRFsuite model ({exc})") from None
    if sorted(crf.labels_) != sorted(labels):
        raise bad("the label alphabet differs from the CRFsuite model's")
    seed, n_seq = obj.get("seed", 0), obj.get("n_sequences", 0)
    if not isinstance(seed, int) or not isinstance(n_seq, int):
        raise bad("'seed' and 'n_sequences' must be integers")
    choice = None
    cvj = obj.get("cross_validation")
    if isinstance(cvj, dict):
        try:
            choice = RegularizationChoice(
                float(cvj["c1"]), float(cvj["c2"]), int(cvj["folds"]),
                tuple((float(s["c1"]), float(s["c2"]), float(s["accuracy"]))
                      for s in cvj["scores"]))
        except (KeyError, TypeError, ValueError):
            raise bad("'cross_validation' is malformed") from None
    return ModelFile(crf, tuple(tasks), features, str(obj.get("featurizer", "")), labels,
                     choice, seed, n_seq)
