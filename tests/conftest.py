"""Shared pytest configuration: ``--slow`` runs tests marked slow (CI does)."""

from __future__ import annotations

import pytest


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--slow", action="store_true", default=False, help="also run slow tests")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if config.getoption("--slow"):
        return
    skip = pytest.mark.skip(reason="slow: run with --slow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(scope="session")
def rover_model(tmp_path_factory):
    """A rover labelling model (150 generated plans, no cross-validation) and its file,
    for the FF-EXPD tests."""
    from explicable.crf.estimator import LabelModel
    from explicable.datasets.rover import generate
    from explicable.features import tail_augmenter

    m = LabelModel(cv=False, seed=0)
    m.fit(generate(150, max_hidden=3, seed=21), augment=tail_augmenter(copies=1))
    path = tmp_path_factory.mktemp("model") / "rover.model"
    m.save(path)
    return m, path
