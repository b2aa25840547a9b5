"""Feature configurations: which extractors run, written ``"plan,progress"`` (family or
extractor names, in order) and stored in the model file."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from explicable.errors import InputError
from explicable.features.base import FAMILIES, registered

#: the configuration of the built-in model
DEFAULT = "plan,progress"


@dataclass(frozen=True)
class FeatureConfig:
    """Which extractors run: family or extractor names, in order (duplicates dropped)."""

    families: tuple[str, ...] = ("plan", "progress")

    @classmethod
    def parse(cls, spec: str | Sequence[str] | FeatureConfig) -> FeatureConfig:
        """From ``"plan,progress"``, a list of names, or a config; :class:`InputError` for
        an unknown name."""
        if isinstance(spec, FeatureConfig):
            return spec
        return _parse(spec if isinstance(spec, str) else ",".join(spec))

    def extractor_names(self) -> list[str]:
        """The extractor names of the configuration, in order."""
        out: list[str] = []
        for fam in self.families:
            for name in FAMILIES.get(fam, [fam]):
                if name not in out:
                    out.append(name)
        return out

    def to_json(self) -> dict[str, Any]:
        return {"families": list(self.families)}

    @classmethod
    def from_json(cls, obj: Any) -> FeatureConfig:
        if not isinstance(obj, dict) or not isinstance(obj.get("families"), list):
            raise InputError("a feature configuration must be {\"families\": [names]}")
        return cls.parse(obj["families"])

    def __str__(self) -> str:
        return ",".join(self.families)


@lru_cache(maxsize=64)
def _parse(spec: str) -> FeatureConfig:
    names: list[str] = []
    for part in spec.split(","):
        p = part.strip()
        if p and p not in names:
            names.append(p)
    if not names:
        raise InputError("no feature families given (e.g. --features plan,progress)")
    known = set(FAMILIES) | set(registered())
    for n in names:
        if n not in known:
            raise InputError(f"unknown feature family or extractor {n!r} (known: "
                             + ", ".join(sorted(known)) + ")")
    return FeatureConfig(tuple(names))
