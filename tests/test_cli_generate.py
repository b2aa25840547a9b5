"""`explicable generate` and `explicable render` through the command line."""

from __future__ import annotations

import sys

import pytest

from explicable.cli import main
from explicable.datasets.rover import generate
from explicable.labels.records import dumps_dataset, read_dataset


def test_generate_rover(tmp_path, capsys):
    out = tmp_path / "d.jsonl"
    assert main(["generate", "rover", "--count", "6", "--seed", "4", "--max-hidden", "2",
                 "--out", str(out), "--quiet"]) == 0
    assert out.read_text() == dumps_dataset(generate(6, max_hidden=2, seed=4))
    assert main(["generate", "rover", "--count", "6", "--seed", "4", "--max-hidden", "2",
                 "--out", str(tmp_path / "e.jsonl")]) == 0
    assert (tmp_path / "e.jsonl").read_bytes() == out.read_bytes()
    assert capsys.readouterr().err == ""  # not a terminal: no progress bar


def test_generate_rover_options(tmp_path):
    out = tmp_path / "d.jsonl"
    assert main(["generate", "rover", "--count", "3", "--grid", "5x4", "--min-hidden", "0",
                 "--max-hidden", "0", "--planner", "optimal", "--out", str(out)]) == 0
    recs = read_dataset(out)
    assert len(recs) == 3
    assert all(r.scenario["grid"] == [5, 4] and r.scenario["hidden"] == [] for r in recs)


@pytest.mark.parametrize("argv, msg", [
    (["--count", "2", "--grid", "4by4"], "expected WxH"),
    (["--count", "-1"], "must be >= 0"),
    (["--count", "2", "--min-hidden", "3", "--max-hidden", "1"], "--min-hidden 3"),
    (["--count", "2", "--grid", "2x2"], "too few"),
    (["--count", "2", "--planner", "bfs"], "invalid choice"),
])
def test_generate_rover_bad_input(tmp_path, capsys, argv, msg):
    try:
        code = main(["generate", "rover", *argv, "--out", str(tmp_path / "x.jsonl")])
    except SystemExit as exc:
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and msg in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x.jsonl").exists()


def test_generate_blocks_missing_module_is_a_clean_error(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "explicable.datasets.blocks", None)
    code = main(["generate", "blocks", "--split", "train", "--out", str(tmp_path / "b.jsonl")])
    assert code == 2
    assert "blocks-world dataset generator is not available" in capsys.readouterr().err


def test_render(tmp_path, capsys):
    data = tmp_path / "d.jsonl"
    assert main(["generate", "rover", "--count", "3", "--out", str(data)]) == 0
    assert main(["render", str(data), "--index", "2", "--out", str(tmp_path / "p.png")]) == 0
    assert (tmp_path / "p.png").read_bytes().startswith(b"\x89PNG")
    assert main(["render", str(data), "--out", str(tmp_path / "p.svg")]) == 0
    assert "<svg" in (tmp_path / "p.svg").read_text()
    assert main(["render", str(data), "--index", "9", "--out", str(tmp_path / "q.png")]) == 2
    assert "no record 9 (the dataset has 3)" in capsys.readouterr().err
    assert main(["render", str(data), "--out", str(tmp_path / "q.gif")]) == 2
    assert ".png or .svg" in capsys.readouterr().err


def test_a_grid_too_large_to_ground_is_a_usage_error(tmp_path, capsys):
    """--grid 100000x100000 ran out of memory after minutes instead of an error line."""
    out = tmp_path / "o.jsonl"
    with pytest.raises(SystemExit) as exc:
        main(["generate", "rover", "--count", "1", "--grid", "100000x100000", "--out", str(out)])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ")
    assert "a grid of at most 10000 cells, not 100000x100000" in err
    assert not out.exists()
