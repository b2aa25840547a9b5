"""Benchmark of the CRF layer (not a test).

Trains a :class:`explicable.crf.sequence.SequenceCRF` on synthetic rover-like sequences (action name,
arguments and about 40 state atoms per item, label pairs driven by the action and the
previous label), then times, on the same 30-item sequences:

* CRFsuite's own tagger (``pycrfsuite.Tagger.tag``),
* our numpy Viterbi decoder (``ViterbiDecoder.decode``),
* θ̂/β̂ of the full decoding, and the incremental FF-EXPD step (extend a prefix by one
  item, then finish with a 20-item suffix) for prefixes of growing length.

Usage: ``.venv/bin/python benchmarks/bench_crf.py [--plans 1900] [--repeat 300] [--cv]``
"""

from __future__ import annotations

import argparse
import random
import time

import pycrfsuite

from explicable.crf.sequence import SequenceCRF
from explicable.crf.tuning import choose_regularization

LABELS = ["START/COLLECT", "START/OBSERVE", "COLLECT/COLLECT", "COLLECT/STORE", "STORE/COLLECT",
          "STORE/OBSERVE", "STORE/-", "OBSERVE/OBSERVE", "OBSERVE/COLLECT", "OBSERVE/-",
          "-/-", "COLLECT/-", "STORE/STORE", "OBSERVE/STORE"]
ACTIONS = ["navigate", "load", "unload", "observe"]


def make_sequence(rng: random.Random, n: int) -> tuple[list[dict], list[str]]:
    items: list[dict] = [{"start": 1.0}]
    labels = [rng.choice(LABELS[:2])]
    for i in range(n):
        act = rng.choice(ACTIONS)
        item: dict = {f"name={act}": 1.0, f"arg0=l{rng.randrange(16)}": 1.0, "pos": i / 30}
        if act == "navigate":
            item[f"arg1=l{rng.randrange(16)}"] = 1.0
        for _ in range(40):
            item[f"atom=(p{rng.randrange(12)} l{rng.randrange(16)})"] = 1.0
        item[f"dh={rng.choice(['-1', '0', '+1'])}"] = 1.0
        items.append(item)
        base = {"navigate": 10, "load": 3, "unload": 4, "observe": 7}[act]
        labels.append(LABELS[(base + LABELS.index(labels[-1]) % 3) % len(LABELS)]
                      if rng.random() < 0.9 else rng.choice(LABELS))
    return items, labels


def per_call(fn, repeat: int, rounds: int = 5) -> float:
    """Seconds per call: the best of ``rounds`` rounds (the machine may be shared)."""
    best = float("inf")
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(repeat):
            fn()
        best = min(best, (time.perf_counter() - t0) / repeat)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plans", type=int, default=1900)
    ap.add_argument("--repeat", type=int, default=300)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cv", action="store_true", help="also time the cross-validation")
    args = ap.parse_args()
    rng = random.Random(args.seed)
    data = [make_sequence(rng, rng.randint(10, 30)) for _ in range(args.plans)]
    xs, ys = [x for x, _ in data], [y for _, y in data]
    t0 = time.perf_counter()
    cv = choose_regularization(xs, ys, seed=args.seed) if args.cv else None
    t1 = time.perf_counter()
    crf = SequenceCRF(c1=0.05, c2=0.01).fit(xs, ys)
    t2 = time.perf_counter()
    print(f"training on {args.plans} sequences ({sum(len(x) for x in xs)} items): "
          f"{t2 - t1:.2f} s" + (f"; cross-validation of c1/c2 {t1 - t0:.2f} s "
                                f"(chose c1={cv.c1}, c2={cv.c2})" if cv else ""))
    dec = crf.decoder_
    tagger = pycrfsuite.Tagger()
    tagger.open_inmemory(crf.to_bytes())

    tests = [make_sequence(rng, 29)[0] for _ in range(50)]   # 30 items: a_0 + 29 actions
    assert all(dec.decode(x) == tagger.tag(x) for x in tests)
    k = iter(range(10**9))

    def pick():
        return tests[next(k) % len(tests)]

    t_tag = per_call(lambda: tagger.tag(pick()), args.repeat)
    t_ours = per_call(lambda: dec.decode(pick()), args.repeat)
    t_meas = per_call(lambda: dec.measures(pick()), args.repeat)
    print(f"30-item sequence: CRFsuite Tagger.tag {t_tag * 1e6:.0f} us, "
          f"numpy Viterbi {t_ours * 1e6:.0f} us (ratio ours/CRFsuite {t_ours / t_tag:.2f}), "
          f"θ̂/β̂ of the full decoding {t_meas * 1e6:.0f} us")

    for plen in (5, 20, 60, 120):
        x, _ = make_sequence(rng, plen + 21)
        state = dec.prefix(x[:plen])
        nxt, suffix = x[plen], x[plen + 1:]
        t_inc = per_call(lambda s=state, a=nxt, b=suffix: s.extend(a).finish(b), args.repeat)
        rows = dec.state_scores(x[plen:])
        t_pre = per_call(lambda s=state, r=rows: s.extend_scores(r[0]).finish_scores(r[1:]),
                         args.repeat)
        t_full = per_call(lambda x=x: dec.measures(x), args.repeat)
        print(f"prefix {plen:3d} + 1 + 20-item suffix: incremental {t_inc * 1e6:.0f} us "
              f"({t_pre * 1e6:.0f} us with pre-scored items), "
              f"full re-decoding {t_full * 1e6:.0f} us")


if __name__ == "__main__":
    main()
