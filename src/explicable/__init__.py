"""explicable: explicable and predictable robot task plans.

Learn how people label plans (a linear-chain CRF over plan features), score a plan's
explicability and predictability, select among candidate plans and synthesize explicable
plans with FF-EXPD.

The Python API (:mod:`explicable.api`) is re-exported here: ``import explicable as ex``,
then ``ex.load_problem``, ``ex.plan``, ``ex.LabelModel`` and the rest of ``__all__``. It
is imported on first use, so the command line starts without it.
"""

from __future__ import annotations

from typing import Any

__version__ = "0.1.0"

#: the public API (defined in :mod:`explicable.api`)
__all__ = [
    "Problem", "load_problem", "Plan", "planners_available", "plan", "candidates",
    "validate", "ExpdSettings", "PRESETS", "preset", "Human", "model_human", "label",
    "generate", "relabel", "LabelModel", "clone", "load_model", "select", "explain_plan", "Explanation",
    "Record", "LabelPair", "read_records", "write_records", "theta", "beta", "Validation",
    "Choice", "InputError", "NoPlanError", "NotFittedError", "UnsupportedFeature",
]


def __getattr__(name: str) -> Any:
    # the API's names, imported lazily (it brings NumPy, CRFsuite and the planners)
    if name in __all__:
        from explicable import api

        return getattr(api, name)
    raise AttributeError(f"module 'explicable' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
