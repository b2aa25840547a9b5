"""Statistics, seeds, sizes and the parallel map of `explicable reproduce`."""

from __future__ import annotations

import io
import math
import sys

import pytest
from scipy import stats as st

from explicable.errors import InputError
from explicable.experiments import runner
from explicable.experiments.registry import parse_only
from explicable.experiments.reproduce import csv_text
from explicable.experiments.stats import independent_t, mean, paired_t, stars, std


def test_mean_and_std_by_hand():
    assert mean([1, 2, 3, 4]) == 2.5
    # sample variance: (2.25 + 0.25 + 0.25 + 2.25) / 3 = 5/3
    assert std([1, 2, 3, 4]) == pytest.approx(math.sqrt(5 / 3))
    assert std([7.0]) == 0.0
    assert mean([]) is None and std([]) is None


def test_paired_t_by_hand():
    # d = a - b = [-1, -1, 1]: mean -1/3, sd sqrt(4/3), t = (-1/3) / (sqrt(4/3)/sqrt(3)) = -0.5
    # with 2 degrees of freedom the two-sided p is 1 - |t| / sqrt(2 + t^2) = 1 - 0.5/1.5
    r = paired_t([1, 2, 4], [2, 3, 3])
    assert r.statistic == pytest.approx(-0.5)
    assert r.p == pytest.approx(2 / 3)
    assert r.paired and r.n == 3
    assert r.mean_a == pytest.approx(7 / 3) and r.mean_b == pytest.approx(8 / 3)


def test_paired_t_sign_and_a_significant_case():
    a = [0.9, 0.95, 1.0, 0.92, 0.97, 0.99]
    b = [0.7, 0.72, 0.8, 0.75, 0.69, 0.8]
    r = paired_t(a, b)
    d = [x - y for x, y in zip(a, b, strict=True)]
    t = mean(d) / (std(d) / math.sqrt(len(d)))
    assert r.statistic == pytest.approx(t)
    assert r.p == pytest.approx(2 * st.t.sf(abs(t), len(d) - 1))
    assert r.p < 0.001 and r.statistic > 0


def test_welch_t_by_hand():
    a, b = [1, 2, 3], [4, 5, 6, 7]
    # var(a) = 1, var(b) = 5/3; se = sqrt(1/3 + 5/12) = sqrt(3/4)
    se = math.sqrt(0.75)
    t = (2 - 5.5) / se
    df = 0.75 ** 2 / ((1 / 3) ** 2 / 2 + (5 / 12) ** 2 / 3)
    r = independent_t(a, b)
    assert not r.paired and r.n == 7
    assert r.statistic == pytest.approx(t)
    assert r.p == pytest.approx(2 * st.t.sf(abs(t), df))


def test_degenerate_samples_have_defined_answers():
    assert paired_t([0.5, 0.5], [0.5, 0.5]).p == 1.0
    same = paired_t([0.1 + 0.2, 0.3], [0.3, 0.3])  # floating noise counts as equal
    assert same.p == 1.0
    const = paired_t([1.0, 2.0, 3.0], [0.5, 1.5, 2.5])  # constant non-zero difference
    assert const.p == 0.0 and const.statistic is None
    assert paired_t([1.0], [0.0]).p is None
    assert paired_t([], []).p is None
    assert independent_t([1, 1], [1, 1]).p == 1.0
    assert independent_t([1, 1], [2, 2]).p == 0.0
    assert independent_t([1], [2, 3]).p is None
    with pytest.raises(ValueError):
        paired_t([1, 2], [1])


def test_stars():
    assert [stars(p) for p in (None, 0.2, 0.04, 0.009, 0.0009)] == ["", "", "*", "**", "***"]


def test_task_seeds_are_deterministic_and_distinct():
    a = [runner.task_seed(0, "E2-k1", i) for i in range(200)]
    assert a == [runner.task_seed(0, "E2-k1", i) for i in range(200)]
    assert len(set(a)) == 200
    assert runner.task_seed(0, "E2-k2", 0) != a[0]
    assert runner.task_seed(1, "E2-k1", 0) != a[0]
    assert all(0 <= s < 2 ** 32 for s in a)


def test_sizes_presets_and_overrides():
    assert runner.sizes_from(None, quick=False) == runner.FULL
    assert runner.sizes_from(None, quick=True) == runner.QUICK
    assert runner.sizes_from("tiny", quick=False) == runner.TINY
    s = runner.sizes_from('{"preset": "tiny", "ks": [2], "e3_trials": 2}', quick=False)
    assert s.ks == (2,) and s.e3_trials == 2 and s.e1_train == runner.TINY.e1_train
    assert runner.sizes_from('{"e2_goals": 7}', quick=True).e2_goals == 7
    for bad in ('{"nope": 1}', "[1]", "{", '{"preset": "huge"}'):
        with pytest.raises(InputError):
            runner.sizes_from(bad, quick=False)
    # the paper's settings (spec 7)
    f = runner.FULL
    assert (f.e1_train, f.e1_test, f.ks, f.model_train) == (1000, 100, (1, 2, 3, 4, 5, 6), 1900)
    assert (f.e2_goals, f.e2_candidates, f.e3_trials, f.e3_problems) == (50, 20, 6, 100)
    assert (f.e3_max_hidden, f.e3_keep_below, f.oracle_plans) == (6, 0.85, 20)


def test_parse_only():
    assert parse_only(None) == ("E1", "E2", "E3", "E4", "E5", "E6", "E7", "E8", "E9")
    assert parse_only("e3, E1") == ("E1", "E3")
    for bad in ("E99", "E1,X", ","):
        with pytest.raises(InputError):
            parse_only(bad)


def test_csv_text_columns_in_first_seen_order():
    text = csv_text([{"a": 1, "b": None}, {"b": 2.5, "c": "x"}])
    assert text == "a,b,c\n1,,\n,2.5,x\n"


def _square_plus_seed(item: int, seed: int) -> tuple[int, int]:
    return item * item, seed


@pytest.mark.slow
def test_executor_serial_and_joblib_agree_in_input_order():
    items = list(range(12))
    serial = runner.Executor(runner.Settings(jobs=1, seed=3, quiet=True))
    with serial as ex:
        assert ex.backend == "serial"
        a = ex.map(_square_plus_seed, items, "test")
    with runner.Executor(runner.Settings(jobs=2, seed=3, quiet=True)) as ex:
        assert ex.backend == "loky"
        b = ex.map(_square_plus_seed, items, "test")
    assert a == b
    assert [x for x, _ in a] == [i * i for i in items]
    assert [s for _, s in a] == [runner.task_seed(3, "test", i) for i in items]


def test_progress_bars_only_on_a_terminal_without_quiet(monkeypatch):
    class Tty(io.StringIO):
        def isatty(self):
            return True

    tty = Tty()
    monkeypatch.setattr(sys, "stderr", tty)
    assert runner.progress_enabled(quiet=False)
    assert not runner.progress_enabled(quiet=True)
    assert list(runner.progress(iter(range(3)), 3, "E9 bar", True)) == [0, 1, 2]
    assert "E9 bar" in tty.getvalue()
    pipe = io.StringIO()
    monkeypatch.setattr(sys, "stderr", pipe)
    assert not runner.progress_enabled(quiet=False)
    assert list(runner.progress(iter(range(3)), 3, "E9 bar", False)) == [0, 1, 2]
    assert pipe.getvalue() == ""
