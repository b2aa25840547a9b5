"""Built-in domains (``rover``, ``blocks``; E7's ``household``, ``warehouse``, ``building``)
and resolving a record's domain to PDDL."""

from __future__ import annotations

from pathlib import Path

from explicable.errors import InputError
from explicable.model.ground import read_text

_HERE = Path(__file__).parent

#: built-in domain name -> the agent's PDDL domain file
BUILTIN: dict[str, Path] = {
    "rover": _HERE / "rover" / "domain.pddl",
    "blocks": _HERE / "blocks" / "domain.pddl",
    # the E7 domains
    "household": _HERE / "household" / "domain.pddl",
    "warehouse": _HERE / "warehouse" / "domain.pddl",
    "building": _HERE / "building" / "domain.pddl",
}


def domain_path(domain: str, base_dir: str | Path | None = None) -> Path:
    """The PDDL file of a record's ``domain``: a built-in name, or a path relative to
    the dataset file's folder ``base_dir``."""
    if domain in BUILTIN:
        return BUILTIN[domain]
    p = Path(domain)
    if not p.is_absolute() and base_dir is not None:
        p = Path(base_dir) / p
    if not p.exists():
        raise InputError(f"domain {domain!r} is neither a built-in domain "
                         f"({', '.join(BUILTIN)}) nor an existing PDDL file", p)
    return p


def domain_text(domain: str, base_dir: str | Path | None = None) -> str:
    """The PDDL text of a record's ``domain``."""
    return read_text(domain_path(domain, base_dir), "domain")
