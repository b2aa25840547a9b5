"""Drawing rover plans."""

from __future__ import annotations

import pytest

from explicable.datasets.rover import generate_record
from explicable.domains.rover.render import draw
from explicable.errors import InputError


def test_png_and_svg(tmp_path):
    rec = generate_record(3)
    draw(rec, tmp_path / "a.png", index=3)
    data = (tmp_path / "a.png").read_bytes()
    assert data.startswith(b"\x89PNG") and len(data) > 10_000
    draw(rec, tmp_path / "a.svg")
    svg = (tmp_path / "a.svg").read_text()
    assert svg.lstrip().startswith("<?xml") and "<svg" in svg
    draw(rec, tmp_path / "b.svg")
    assert (tmp_path / "b.svg").read_text() == svg  # reproducible bytes


def test_unlabelled_plan_and_bad_suffix(tmp_path):
    rec = generate_record(1)
    rec.labels = None
    draw(rec, tmp_path / "u.png")
    assert (tmp_path / "u.png").stat().st_size > 0
    with pytest.raises(InputError, match="png or .svg"):
        draw(rec, tmp_path / "u.jpg")
