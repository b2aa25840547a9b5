"""θ and β (spec section 2): the worked example, hand-computed edge cases, a cross-check."""

from __future__ import annotations

import random

import pytest

from explicable.labels.measures import MEASURES, beta, register_measure, theta
from explicable.labels.pairs import START, LabelPair, pair


def seq(*keys: str) -> list[LabelPair]:
    return [LabelPair.from_key(k) for k in keys]


def test_worked_example_of_spec_section_2():
    labels = [pair(START, "C"), pair("C", "S"), pair("C", "S"), pair("O", "S"), pair()]
    assert theta(labels) == pytest.approx(3 / 4)
    assert beta(labels) == pytest.approx(1 / 5)


@pytest.mark.parametrize(("keys", "th", "be"), [
    # N = 0: θ = 1; a_0 counts when its next label is empty (all later next labels are)
    (["START/-"], 1.0, 1.0),
    # N = 0, next {C}: j = N = 0, L(a_0) = {START} != {C}
    (["START/C"], 1.0, 0.0),
    # everything empty: only a_0 counts (|{START}| = 1 and all next labels empty)
    (["START/-", "-/-", "-/-"], 0.0, 1 / 3),
    # no different label follows a_1: j = N, L(a_N) = {C} = L²(a_1); a_2 (last) likewise
    (["START/C", "C/C", "C/C"], 1.0, 1.0),
    (["START/C", "C/S", "C/-"], 1.0, 2 / 3),
    # "for all k >= i: L²(a_k) = ∅" makes a_1 count although L(a_2) = {S} != ∅
    (["START/C", "C/-", "S/-"], 1.0, 1.0),
    # ... but not when a later next label is non-empty
    (["START/C", "C/-", "S/O", "O/-"], 1.0, 3 / 4),
    # two current tasks never count for β
    (["START/-", "C+S/-"], 1.0, 1 / 2),
    (["START/C+S", "C+S/-"], 1.0, 1 / 2),
    # a_0 counts; a_1: j = 2, L(a_2) = ∅ != {O}; a_2: |∅| != 1; a_3 (last): next ∅ and
    # nothing after, so the "all later next labels empty" clause counts it
    (["START/C", "C/O", "-/-", "O/-"], 2 / 3, 2 / 4),
])
def test_hand_computed_cases(keys, th, be):
    labels = seq(*keys)
    assert theta(labels) == pytest.approx(th)
    assert beta(labels) == pytest.approx(be)


def test_last_label_compares_with_itself():
    # a_2 is the last action: j = N = 2, so L²(a_2) = L(a_2) = {S} counts
    assert beta(seq("START/S", "S/-", "S/S")) == pytest.approx(2 / 3)
    # a_1: j = N = 2, L(a_2) = {S}, L²(a_1) = ∅ != {S}, a later next label non-empty
    # a_0: j = 1, L(a_1) = {S} = L²(a_0)


def test_empty_label_list_is_refused():
    with pytest.raises(ValueError):
        theta([])
    with pytest.raises(ValueError):
        beta([])


def _beta_literal(labels: list[LabelPair]) -> float:
    """β written directly from the formula, O(N²)."""
    n = len(labels) - 1
    total = 0
    for i in range(n + 1):
        cur = labels[i].current
        if len(cur) != 1:
            continue
        j = next((k for k in range(i + 1, n + 1) if labels[k].current != cur), n)
        if labels[i].next == labels[j].current or all(
                not labels[k].next for k in range(i, n + 1)):
            total += 1
    return total / (n + 1)


def test_beta_matches_the_literal_formula_on_random_sequences():
    rng = random.Random(7)
    options = [(), ("A",), ("B",), ("A", "B")]
    for _ in range(2000):
        n = rng.randrange(0, 9)
        labels = [pair(START, rng.choice(options))]
        labels += [pair(rng.choice(options), rng.choice(options)) for _ in range(n)]
        b, t = beta(labels), theta(labels)
        assert b == pytest.approx(_beta_literal(labels))
        assert 0.0 <= b <= 1.0 and 0.0 <= t <= 1.0
        if n:
            assert t == pytest.approx(sum(bool(lp.current) for lp in labels[1:]) / n)


def test_registry_holds_the_defaults_and_takes_plugins():
    assert MEASURES["theta"] is theta and MEASURES["beta"] is beta
    register_measure("share_single", lambda ls: sum(len(x.current) == 1 for x in ls) / len(ls))
    try:
        assert MEASURES["share_single"](seq("START/-", "A+B/-")) == 0.5
    finally:
        del MEASURES["share_single"]
    with pytest.raises(ValueError):
        register_measure("not a name", theta)
