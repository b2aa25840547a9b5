"""EXPD-SELECT, RAND-SELECT, ORACLE-SELECT and grouping candidates by problem."""

from __future__ import annotations

from collections import Counter

import pytest

from explicable.errors import InputError
from explicable.labels.pairs import pair
from explicable.labels.records import Record
from explicable.synthesis.select import expd_select, group_by_problem, oracle_select, rand_select


class FakeModel:
    """predict_measures from a table keyed by record id."""

    def __init__(self, table):
        self.table = table

    def predict_measures(self, record):
        return self.table[record.id]


def rec(rid, problem="p", labels=None, scenario=None):
    return Record(id=rid, domain="rover", plan=["(a)"] * (len(labels) - 1 if labels else 1),
                  tasks=["T"], problem=problem, labels=labels, scenario=scenario)


def test_expd_select_by_theta_and_beta_ties_go_first():
    cands = [rec("a"), rec("b"), rec("c")]
    m = FakeModel({"a": (0.5, 0.9), "b": (0.8, 0.1), "c": (0.8, 0.3)})
    ch = expd_select(m, cands, "theta")
    assert (ch.index, ch.record.id, ch.value) == (1, "b", 0.8)
    assert expd_select(m, cands, "beta").record.id == "a"
    with pytest.raises(InputError):
        expd_select(m, cands, "gamma")
    with pytest.raises(InputError):
        expd_select(m, [], "theta")


def test_rand_select_is_seeded_and_uniform():
    cands = [rec(str(i)) for i in range(4)]
    assert rand_select(cands, seed=3).index == rand_select(cands, seed=3).index
    counts = Counter(rand_select(cands, seed=s).index for s in range(4000))
    assert set(counts) == {0, 1, 2, 3}
    assert all(850 < c < 1150 for c in counts.values())


def test_oracle_select_uses_the_records_labels():
    good = [pair("START", "T"), pair("T", ()), pair("T", ())]        # θ = 1
    bad = [pair("START", "T"), pair((), ()), pair("T", ())]          # θ = 1/2
    cands = [rec("x", labels=bad), rec("y", labels=good)]
    ch = oracle_select(cands, "theta")
    assert ch.record.id == "y" and ch.value == 1.0
    with pytest.raises(InputError, match="no labels"):
        oracle_select([rec("z")], "theta")


def test_group_by_problem():
    rs = [rec("a", "p1"), rec("b", "p2"), rec("c", "p1")]
    assert [(n, [r.id for r in m]) for n, m in group_by_problem(rs)] == [
        ("a", ["a", "c"]), ("b", ["b"])]
    assert [r.id for r in group_by_problem(rs, "all")[0][1]] == ["a", "b", "c"]
    s1 = {"grid": [4, 4], "rover": [0, 0], "hidden": [[1, 1]]}
    s2 = {"grid": [4, 4], "rover": [0, 0], "hidden": [[2, 2]]}
    hs = [rec("h1", "q1", scenario=s1), rec("h2", "q2", scenario=s2)]
    assert len(group_by_problem(hs, "problem")) == 2
    assert len(group_by_problem(hs, "public-goal")) == 1
    with pytest.raises(InputError):
        group_by_problem(rs, "nope")


def test_a_group_of_group_by_problem_is_taken_as_its_records():
    cands = [rec("a", problem="p"), rec("b", problem="p"), rec("c", problem="q")]
    m = FakeModel({"a": (0.5, 0.9), "b": (0.8, 0.1), "c": (0.9, 0.3)})
    groups = group_by_problem(cands)
    assert [name for name, _ in groups] == ["a", "c"]
    ch = expd_select(m, groups[0])
    assert (ch.index, ch.record.id, ch.value) == (1, "b", 0.8)
    assert rand_select(groups[1]).record.id == "c"
    with pytest.raises(InputError, match=r"not tuple \(group_by_problem gives \(name, records\)"):
        expd_select(m, groups)
