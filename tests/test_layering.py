"""The package layout: each folder is one stage and imports run one way (docs/DEVELOPING.md)."""

from __future__ import annotations

import ast
from pathlib import Path

import explicable

ROOT = Path(explicable.__file__).parent

#: the stages in import order: a module may import its own stage and the stages before it
STAGES = ["errors", "wording", "fileio", "console", "model", "heuristics", "search", "labels",
          "domains", "features", "crf", "synthesis", "datasets", "explain", "experiments", "api",
          "commands", "cli", "__main__"]
#: the labelling web app stands apart: it uses these stages only, and only commands use it
LABELLING_USES = {"errors", "fileio", "console", "model", "labels", "domains", "labelling"}
#: so do the unified-planning engines: they use the public API and the stages up to
#: datasets (K*'s plans), and nothing in the toolkit imports them (unified-planning is an
#: optional extra)
UP_USES = set(STAGES[:STAGES.index("datasets") + 1]) | {"api", "up"}


def stage(module: str) -> str:
    """The stage of a dotted module name under ``explicable`` (``""`` for the package)."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def imports(path: Path) -> list[tuple[int, str]]:
    """The ``explicable`` modules ``path`` imports (anywhere in it), with line numbers;
    relative imports stay inside their package and are not listed."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            if node.module == "explicable":  # from explicable import <module>
                out += [(node.lineno, f"explicable.{a.name}") for a in node.names
                        if not a.name.startswith("__")]
            elif node.module.startswith("explicable."):
                out.append((node.lineno, node.module))
        elif isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names if a.name.startswith("explicable.")]
    return out


def test_imports_run_one_way() -> None:
    bad = []
    for path in sorted(ROOT.rglob("*.py")):
        here = stage("explicable." + path.relative_to(ROOT).with_suffix("").as_posix()
                     .replace("/", "."))
        for line, target in imports(path):
            where = f"{path.relative_to(ROOT)}:{line}"
            there = stage(target)
            if here in ("", "__init__") or there == "":
                continue
            if here == "labelling":
                ok = there in LABELLING_USES
            elif there == "labelling":
                ok = here in ("commands", "cli")
            elif here == "up":
                ok = there in UP_USES
            elif there == "up":
                ok = False
            else:
                assert here in STAGES, f"{where}: module outside the known stages"
                assert there in STAGES, f"{where}: imports {target}, outside the known stages"
                ok = STAGES.index(there) <= STAGES.index(here)
            if not ok:
                bad.append(f"{where}: {here} imports {target}")
    assert not bad, "imports against the layering:\n" + "\n".join(bad)


def test_the_check_sees_a_backward_import(tmp_path: Path) -> None:
    f = tmp_path / "m.py"
    f.write_text("def f():\n    from explicable.synthesis import ff_expd\n")
    assert imports(f) == [(2, "explicable.synthesis")]
    assert STAGES.index(stage("explicable.synthesis")) > STAGES.index("search")
