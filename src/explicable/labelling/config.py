"""The study file (``study.toml``, read with :mod:`tomllib`): what participants read, who
may take part, which plans each one labels, the quality checks and the export.

Every key is optional (:data:`DEFAULTS` is the study without a file); an unknown key, a
wrong type or a bad value is an :class:`~explicable.errors.InputError` naming the key, e.g.
``study.toml: assignment.annotators_per_plan: expected a positive integer, got 'three'``.
File names inside (``consent_file``, ``practice.dataset``) are relative to the study file.
See docs/labelling.md for the whole format.
"""

from __future__ import annotations

import copy
import math
import string
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from markdown_it import MarkdownIt

from explicable.errors import InputError

#: the study without a file; the structure every study file is checked against
DEFAULTS: dict[str, Any] = {
    "title": "Label robot plans",
    "seed": 0,
    "pages": {"consent": "", "consent_file": "", "instructions": "", "instructions_file": "",
              "debrief": "", "debrief_file": ""},
    "tasks": {},          # task name -> plain words
    "actions": {},        # action schema -> sentence template, e.g. "drive from {from} to {to}"
    "goals": {},          # predicate -> sentence template
    "participants": {"mode": "open", "cap": 100, "invitations": 0, "ask_name": True,
                     "url_parameters": ["PROLIFIC_PID", "STUDY_ID", "SESSION_ID"],
                     "joins_per_minute": 30},
    "assignment": {"annotators_per_plan": 0, "plans_per_participant": 0, "order": "random"},
    "practice": {"dataset": ""},
    "attention": [],      # [{plan, step, current?, next?, instruction?}]
    "quality": {"min_seconds_per_step": 2.0, "same_answer_steps": 10},
    "completion": {"code": "", "redirect": ""},
    "export": {"answer": "last", "names": False, "parameters": False},
    "estimate": {"seconds_per_step": 10.0, "seconds_per_plan": 20.0},
}

_ATTENTION_KEYS = {"plan": str, "step": int, "current": list, "next": list, "instruction": str}

DEFAULT_CONSENT = """\
## About this study

You will watch a robot carry out plans, one action at a time, and say what you think it is
doing. There are no right or wrong answers: we want to know how the plans look to you.
Your answers are stored under a pseudonym.

You may stop at any time; **Withdraw** (top right) deletes all your answers.
"""
DEFAULT_DEBRIEF = """\
## Thank you!

The study looks at which robot plans people find easy to follow. Your answers help to
build robots whose behaviour makes sense to the people around them.
"""

_MD = MarkdownIt("commonmark", {"html": False, "linkify": False, "typographer": False})
_MD.validateLink = lambda url: url.strip().lower().startswith(("http://", "https://", "mailto:"))


def render_markdown(text: str) -> str:
    """Markdown to HTML (CommonMark by markdown-it-py); raw HTML is escaped, links other
    than http(s)/mailto are dropped."""
    return _MD.render(text)


@dataclass(frozen=True)
class Attention:
    """A gold step: the answer it must get and an optional instruction shown with it."""

    plan: str
    step: int
    current: frozenset[str] | None
    next: frozenset[str] | None
    instruction: str


@dataclass(frozen=True)
class StudyConfig:
    """A checked study file (``raw`` holds every key, defaults filled in)."""

    raw: dict[str, Any]
    base_dir: Path | None
    where: str

    def __getitem__(self, key: str) -> Any:
        return self.raw[key]

    @property
    def attention(self) -> list[Attention]:
        out = []
        for a in self.raw["attention"]:
            out.append(Attention(a["plan"], a["step"],
                                 frozenset(a["current"]) if "current" in a else None,
                                 frozenset(a["next"]) if "next" in a else None,
                                 a.get("instruction", "")))
        return out

    def page(self, name: str) -> str:
        """The Markdown of page ``name`` (consent, instructions, debrief) as safe HTML."""
        pages = self.raw["pages"]
        text = pages[name]
        if pages[name + "_file"]:
            path = self._path(pages[name + "_file"])
            try:
                text = path.read_text(encoding="utf-8")
            except (OSError, UnicodeDecodeError) as exc:
                raise InputError(f"pages.{name}_file: cannot read {path}: {exc}",
                                 self.where) from None
        if not text:
            text = {"consent": DEFAULT_CONSENT, "debrief": DEFAULT_DEBRIEF}.get(name, "")
        return render_markdown(text) if text else ""

    def practice_path(self) -> Path | None:
        name = self.raw["practice"]["dataset"]
        return self._path(name) if name else None

    def _path(self, name: str) -> Path:
        p = Path(name)
        return p if p.is_absolute() or self.base_dir is None else self.base_dir / p

    def design(self) -> dict[str, Any]:
        """The keys that decide what is recorded (a database keeps them fixed)."""
        return {"seed": self.raw["seed"], "assignment": self.raw["assignment"],
                "attention": self.raw["attention"]}


def default_study() -> StudyConfig:
    return StudyConfig(copy.deepcopy(DEFAULTS), None, "(default study)")


def load_study(path: str | Path | None) -> StudyConfig:
    """The study file at ``path`` checked against :data:`DEFAULTS` (None: the defaults)."""
    if path is None:
        return default_study()
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError("study file not found", p) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read the study file: {exc}", p) from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"not valid TOML: {exc}", p) from None
    where = str(p)
    raw = copy.deepcopy(DEFAULTS)
    _merge(raw, data, "", where)
    _check(raw, where)
    config = StudyConfig(raw, p.parent, where)
    for name in ("consent", "instructions", "debrief"):
        config.page(name)  # files exist and read
    return config


def _fail(key: str, message: str, where: str) -> InputError:
    return InputError(f"{key}: {message}", where)


def _merge(into: dict[str, Any], data: dict[str, Any], prefix: str, where: str) -> None:
    free = prefix.rstrip(".") in ("tasks", "actions", "goals")
    for key, value in data.items():
        full = prefix + key
        if free:
            if not isinstance(value, str):
                raise _fail(full, f"expected a string, got {value!r}", where)
            into[key] = value
            continue
        if key not in into:
            known = ", ".join(sorted(into)) or "none"
            raise _fail(full, f"unknown key (known here: {known})", where)
        default = into[key]
        if isinstance(default, dict):
            if not isinstance(value, dict):
                raise _fail(full, f"expected a table, got {value!r}", where)
            _merge(default, value, full + ".", where)
        elif key == "attention":
            if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
                raise _fail(full, "expected [[attention]] tables", where)
            for i, item in enumerate(value):
                for k, v in item.items():
                    kind = _ATTENTION_KEYS.get(k)
                    name = f"attention[{i}].{k}"
                    if kind is None:
                        raise _fail(name, f"unknown key (known: {', '.join(_ATTENTION_KEYS)})",
                                    where)
                    if kind is int and (isinstance(v, bool) or not isinstance(v, int)):
                        raise _fail(name, f"expected an integer, got {v!r}", where)
                    if kind is list and not (isinstance(v, list)
                                             and all(isinstance(t, str) for t in v)):
                        raise _fail(name, f"expected a list of task names, got {v!r}", where)
                    if kind is str and not isinstance(v, str):
                        raise _fail(name, f"expected a string, got {v!r}", where)
                for k in ("plan", "step"):
                    if k not in item:
                        raise _fail(f"attention[{i}].{k}", "missing", where)
                if "current" not in item and "next" not in item:
                    raise _fail(f"attention[{i}]", "give 'current', 'next' or both", where)
            into[key] = value
        else:
            _check_type(full, default, value, where)
            into[key] = value


def _check_type(key: str, default: Any, value: Any, where: str) -> None:
    if isinstance(default, bool):
        ok, what = isinstance(value, bool), "true or false"
    elif isinstance(default, int):
        ok, what = isinstance(value, int) and not isinstance(value, bool), "an integer"
    elif isinstance(default, float):
        # TOML has nan and inf: an infinite estimate made every study page a 500
        ok = isinstance(value, int | float) and not isinstance(value, bool) \
            and math.isfinite(value)
        what = "a finite number"
    elif isinstance(default, str):
        ok, what = isinstance(value, str), "a string"
    elif isinstance(default, list):
        ok = isinstance(value, list) and all(isinstance(v, str) for v in value)
        what = "a list of strings"
    else:  # pragma: no cover - DEFAULTS has no other kinds
        ok, what = False, type(default).__name__
    if not ok:
        raise _fail(key, f"expected {what}, got {value!r}", where)


def _one_of(key: str, value: str, choices: tuple[str, ...], where: str) -> None:
    if value not in choices:
        raise _fail(key, f"expected one of {', '.join(repr(c) for c in choices)}, "
                         f"got {value!r}", where)


def _check(raw: dict[str, Any], where: str) -> None:
    p, a = raw["participants"], raw["assignment"]
    _one_of("participants.mode", p["mode"], ("open", "invite"), where)
    _one_of("assignment.order", a["order"], ("random", "dataset"), where)
    _one_of("export.answer", raw["export"]["answer"], ("first", "last"), where)
    for key, value, low in (("participants.cap", p["cap"], 1),
                            ("participants.invitations", p["invitations"], 0),
                            ("participants.joins_per_minute", p["joins_per_minute"], 1),
                            ("assignment.annotators_per_plan", a["annotators_per_plan"], 0),
                            ("assignment.plans_per_participant", a["plans_per_participant"], 0),
                            ("quality.same_answer_steps", raw["quality"]["same_answer_steps"], 0)):
        if value < low:
            raise _fail(key, f"must be at least {low}, got {value}", where)
    for key in ("min_seconds_per_step",):
        if raw["quality"][key] < 0:
            raise _fail(f"quality.{key}", "must not be negative", where)
    for key in ("seconds_per_step", "seconds_per_plan"):
        if raw["estimate"][key] < 0:
            raise _fail(f"estimate.{key}", "must not be negative", where)
    if p["mode"] == "invite" and p["invitations"] == 0:
        raise _fail("participants.invitations", "mode 'invite' needs invitations >= 1", where)
    for name in p["url_parameters"]:
        if not name or not all(c.isalnum() or c in "_-" for c in name) or len(name) > 40:
            raise _fail("participants.url_parameters", f"bad parameter name {name!r}", where)
    red = raw["completion"]["redirect"]
    if red and not red.startswith(("https://", "http://")):
        raise _fail("completion.redirect", f"expected an http(s) URL, got {red!r}", where)
    fmt = string.Formatter()
    for table in ("actions", "goals"):
        for name, template in raw[table].items():
            try:
                fields = [f for _, f, _, _ in fmt.parse(template) if f is not None]
            except ValueError as exc:
                raise _fail(f"{table}.{name}", f"bad template {template!r}: {exc}",
                            where) from None
            for f in fields:
                if not f or any(c in f for c in ".[]!:"):
                    raise _fail(f"{table}.{name}", f"bad placeholder {{{f}}} in {template!r}: "
                                "use a parameter name such as {from} or a position {0}",
                                where)
