"""Plain-language text of the page: actions and goals from the study file's sentence
templates, the change an action made, and a text description of each picture.

A template names the schema's parameters as in the domain file (``navigate ?from ?to`` ->
``"drive from {from} to {to}"``) or by position (``{0}``); objects keep the names the
picture shows. The parameter names come from Fast Downward's PDDL parser.
"""

from __future__ import annotations

import contextlib
import io
import string
from functools import lru_cache
from pathlib import Path
from typing import Any

from explicable.errors import InputError
from explicable.labelling.states import parse_atom


@lru_cache(maxsize=32)
def _signatures(domain_text: str) -> tuple[dict[str, list[str]], dict[str, list[str]]]:
    from fast_downward.translate.pddl_parser import lisp_parser, parsing_functions

    with contextlib.redirect_stdout(io.StringIO()):
        nested = lisp_parser.parse_nested_list(io.StringIO(domain_text))
        parts = list(parsing_functions.parse_domain_pddl(parsing_functions.Context(), nested))
    preds, actions = parts[5], parts[8]
    return ({a.name: [p.name.lstrip("?") for p in a.parameters] for a in actions},
            {p.name: [x.name.lstrip("?") for x in p.arguments] for p in preds})


class Phrasing:
    """Sentences for one domain: ``actions``/``goals`` map a schema or predicate name to a
    template; a template of one of the domain's schemas must use only its parameters (an
    :class:`InputError` naming the key)."""

    def __init__(self, domain_text: str | None, actions: dict[str, str],
                 goals: dict[str, str], where: str = "study file"):
        self.actions, self.goals = dict(actions), dict(goals)
        self._act: dict[str, list[str]] = {}
        self._pred: dict[str, list[str]] = {}
        if domain_text is not None and (actions or goals):
            try:
                self._act, self._pred = _signatures(domain_text)
            except Exception:  # the translator raises SystemExit/ParseError on bad PDDL
                self._act, self._pred = {}, {}
        for table, templates, sigs in (("actions", self.actions, self._act),
                                       ("goals", self.goals, self._pred)):
            for name, template in templates.items():
                if name not in sigs:
                    continue   # another domain's (Study checks that some domain has it)
                params = sigs[name]
                for _, f, _, _ in string.Formatter().parse(template):
                    if f is None or f in params or (f.isdigit() and int(f) < len(params)):
                        continue
                    raise InputError(f"{table}.{name}: placeholder {{{f}}} is not a parameter "
                                     f"of {name} (its parameters: "
                                     f"{', '.join(params) or 'none'}; or 0..{len(params) - 1})",
                                     where)

    @property
    def known(self) -> dict[str, set[str]]:
        """The domain's action schemas and predicates (empty when it could not be read)."""
        return {"actions": set(self._act), "goals": set(self._pred)}

    def _say(self, text: str, templates: dict[str, str], sigs: dict[str, list[str]]
             ) -> str | None:
        parsed = parse_atom(text)
        if parsed is None or parsed[0] not in templates:
            return None
        name, args = parsed
        params = sigs.get(name, [])
        try:
            return templates[name].format(*args, **dict(zip(params, args, strict=False)))
        except (KeyError, IndexError):
            return None

    def action(self, action: str) -> str | None:
        """The sentence of a ground action such as ``(navigate l0 l1)`` (None: no template)."""
        return self._say(action, self.actions, self._act)

    def goal(self, atom: str) -> str | None:
        return self._say(atom, self.goals, self._pred)


def phrasing_for(domain: str, base_dir: Path | None, actions: dict[str, str],
                 goals: dict[str, str], where: str) -> Phrasing:
    from explicable.domains import domain_text

    try:
        text = domain_text(domain, base_dir)
    except InputError:
        text = None
    return Phrasing(text, actions, goals, where)


def changes(before: list[str] | None, after: list[str] | None) -> dict[str, list[str]]:
    """The atoms an action made true (``added``) and false (``removed``)."""
    if before is None or after is None:
        return {"added": [], "removed": []}
    b, a = set(before), set(after)
    return {"added": sorted(a - b), "removed": sorted(b - a)}


def describe(drawing: dict[str, Any]) -> str:
    """A text description of a picture, for screen readers."""
    kind = drawing.get("kind")
    if kind == "rover":
        def name(c: list[int]) -> str:
            return f"l{c[1] * drawing['width'] + c[0]}"

        parts = [f"A grid of {drawing['width']} by {drawing['height']} cells."]
        if drawing.get("rover"):
            parts.append(f"The rover is at {name(drawing['rover'])}"
                         + (", carrying a resource." if drawing.get("loaded") else "."))
        res = drawing.get("resources") or []
        parts.append("Resources at " + ", ".join(name(c) for c in res) + "." if res
                     else "No resource left on the ground.")
        for st in drawing.get("storages") or []:
            parts.append(f"Storage at {name(st['cell'])}, "
                         + ("full." if st["full"] else "empty."))
        for o in drawing.get("observations") or []:
            parts.append(f"Cell {name(o['cell'])} to observe: "
                         + ("observed." if o["done"] else "not observed yet."))
        return " ".join(parts)
    if kind == "blocks":
        stacks = drawing.get("stacks") or []
        parts = []
        for s in stacks:
            parts.append(("Block " + s[0] + " on the table") if len(s) == 1
                         else "Stack from the table up: " + ", ".join(s))
        hand = drawing.get("holding")
        parts.append(f"The hand holds {hand}." if hand else "The hand is empty.")
        return ". ".join(p.rstrip(".") for p in parts[:-1]) + (". " if parts[:-1] else "") \
            + parts[-1]
    return ""
