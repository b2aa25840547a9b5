"""The experiment protocol: what ``explicable reproduce`` needs from one experiment module.

An experiment module (``e1.py``, ``e2.py``, ...) defines one object that satisfies
:class:`Experiment` and is listed once in :mod:`explicable.experiments.registry`; the run
(:func:`explicable.experiments.reproduce.run`) is a loop over those objects:

1. the long independent *preparations* the selected experiments need (trained models,
   problem sets; :attr:`Experiment.preparations` and the shared ones of
   :mod:`explicable.experiments.prepare`) run first, in parallel;
2. each experiment's :meth:`Experiment.run` gets a :class:`Context` (settings, the
   executor for its parallel tasks, the prepared values) and returns an :class:`Outcome`:
   its entries of ``results.json``, its CSV tables and facts for the report;
3. :meth:`Experiment.plots` draws its figures and :meth:`Experiment.sections` gives its
   report sections (:class:`Section`).

One module may answer to several names (``E3``, ``E4`` and ``E5`` share their problems).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from explicable.experiments.runner import Executor, Settings

#: a row of a results table (one CSV line, one results.json row)
Row = dict[str, Any]
#: a preparation step: settings in, a picklable value out (a model, a problem set)
Preparation = Callable[[Settings], Any]


@dataclass(frozen=True)
class Context:
    """What an experiment's :meth:`~Experiment.run` gets."""

    settings: Settings
    executor: Executor
    #: the values of the preparations it :meth:`~Experiment.needs`, by name
    prepared: Mapping[str, Any]
    #: its names selected in this run (after :attr:`~Experiment.implies`)
    names: tuple[str, ...]


@dataclass
class Outcome:
    """What an experiment returns: ``results`` (name -> rows or object, the schema of
    ``interfaces.md``), ``tables`` (CSV file stem -> rows) and ``info`` (name -> facts for
    the report, e.g. ``weights``, ``search``, ``fallbacks``, ``problems``)."""

    results: dict[str, Any] = field(default_factory=dict)
    tables: dict[str, list[Row]] = field(default_factory=dict)
    info: dict[str, dict[str, Any]] = field(default_factory=dict)


@dataclass(frozen=True)
class Section:
    """One section of ``report.md``: ``## title``, the paper's result, then ``lines``."""

    name: str
    title: str
    paper: str
    lines: list[str]


class Experiment(Protocol):
    """One experiment module's entry point (see the module docstring)."""

    #: the names ``--only`` accepts, in report order (e.g. ``("E3", "E4", "E5")``)
    names: tuple[str, ...]
    #: what it does, for the progress messages (``"synthesis"``)
    description: str
    #: results.json entries it writes: name -> (the keys of one row, is a list of rows)
    schema: Mapping[str, tuple[tuple[str, ...], bool]]
    #: name -> the name it needs to run too (``{"E5": "E4"}``: E5 is E4's plan lengths)
    implies: Mapping[str, str]
    #: its own preparation steps, by name (shared ones are in ``prepare.SHARED``)
    preparations: Mapping[str, Preparation]

    def needs(self, names: tuple[str, ...]) -> tuple[str, ...]:
        """The preparations the run of ``names`` needs."""
        ...

    def run(self, ctx: Context) -> Outcome:
        """Run ``ctx.names``."""
        ...

    def plots(self, results: Mapping[str, Any], info: Mapping[str, Mapping[str, Any]],
              names: tuple[str, ...], out: Path) -> dict[str, str]:
        """Draw the figures of ``names`` into ``out``; name -> file name."""
        ...

    def sections(self, results: Mapping[str, Any], info: Mapping[str, Mapping[str, Any]],
                 names: tuple[str, ...]) -> list[Section]:
        """The report sections of ``names`` (those present in ``results``)."""
        ...
