"""Viterbi decoding of a trained CRFsuite model in numpy, full and incremental.

:class:`ViterbiDecoder` reads the exact (float64) weights out of a CRFsuite model file
(``lCRF`` format, the bytes :class:`explicable.crf.estimator.SequenceCRF` keeps) and labels item
sequences with the same arithmetic and the same tie-breaking as ``pycrfsuite.Tagger.tag``,
so both give identical label sequences. (``Tagger.info()`` is not used: its text dump
rounds the weights to six decimals.)

The incremental API serves planning (FF-EXPD, spec section 6), where many candidate plans
share a prefix: a :class:`PrefixState` holds the Viterbi scores after a prefix of items
and, for each possible label of the prefix's last item, a summary of the best labelling of
the prefix ending in that label -- enough to finish ``θ`` and ``β`` (spec section 2) of the
decoding of ``prefix + suffix`` in ``O(len(suffix))``::

    state = decoder.prefix(items_of_plan_so_far)        # or decoder.start(f0).extend(f1)...
    child = state.extend(item_of_next_action)           # a new state; ``state`` is unchanged
    theta_hat, beta_hat = child.finish(relaxed_plan_items)

Items are feature dicts ``{attribute: value}`` (a string value ``v`` means attribute
``"key:v"`` with value 1, as in pycrfsuite) or iterables of attribute names (value 1).
The score of label ``y`` at an item is ``Σ value · w(attribute, y)``; attributes the model
does not know are ignored.

The β summary per last label ``y`` (all counts are over the prefix ``a_0 … a_t``):

* ``fixed`` -- positions that count for β whatever follows (their ``j`` lies inside the
  prefix and ``L²(a_i) = L(a_j)``);
* ``cond`` -- positions whose ``j`` lies inside the prefix, that do not count by the first
  condition, have a one-task current label and only empty next labels from ``i`` to ``t``:
  they count exactly when every later next label is empty too;
* the *pending run*: the positions of the last run of equal current labels (the current
  label is the one of ``y``), whose ``j`` is not known yet. For a one-task run, ``counts[s]``
  is the number of its positions with next label ``s`` and ``tail`` the number of its
  positions with only empty next labels from there to ``t``. When the suffix starts a new
  run with current label ``d``, ``counts[d]`` become fixed and (if ``d ≠ ∅``) ``tail``
  becomes conditional; at the end of the plan ``j = N`` and ``d`` is the run's own label.
"""

from __future__ import annotations

import struct
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from itertools import chain, repeat
from typing import Any

import numpy as np

from explicable.labels.pairs import LabelPair

#: one item: ``{attribute: value}`` or attribute names
Item = Mapping[str, Any] | Iterable[str]

_HEADER = struct.Struct("<4sI4sIIIIIIIII")
_CHUNK = struct.Struct("<4sII")
_CQDB = struct.Struct("<4sIIIII")
_FEATURE = np.dtype([("type", "<u4"), ("src", "<u4"), ("dst", "<u4"), ("weight", "<f8")])
_FT_STATE, _FT_TRANS = 0, 1
_NUMERIC = frozenset((float, int, bool))


class ModelFormatError(ValueError):
    """The bytes are not a CRFsuite first-order CRF model (or are damaged)."""


def _cqdb_strings(data: bytes, offset: int, count: int) -> list[str]:
    """The strings of a CRFsuite CQDB chunk (a string <-> id table), in id order."""
    try:
        chunk, _size, _flag, _order, bwd_size, bwd_offset = _CQDB.unpack_from(data, offset)
    except struct.error:
        raise ModelFormatError("truncated string table") from None
    if chunk != b"CQDB" or bwd_size < count:
        raise ModelFormatError("bad string table")
    out: list[str | None] = [None] * count
    base = offset + bwd_offset
    for i in range(bwd_size):
        try:
            (rec,) = struct.unpack_from("<I", data, base + 4 * i)
            rid, ksize = struct.unpack_from("<II", data, offset + rec)
        except struct.error:
            raise ModelFormatError("truncated string table") from None
        start = offset + rec + 8
        raw = data[start:start + ksize]
        if rid >= count or len(raw) != ksize or ksize == 0 or raw[-1] != 0:
            raise ModelFormatError("bad string table entry")
        out[rid] = raw[:-1].decode("utf-8", errors="surrogateescape")
    if any(s is None for s in out):
        raise ModelFormatError("string table misses ids")
    return out  # type: ignore[return-value]


@dataclass(frozen=True)
class ModelWeights:
    """The parameters of a CRFsuite model: label names in CRFsuite's id order, attribute
    name -> row of ``state`` (``(n_attrs, n_labels)``), ``trans[from, to]``."""

    labels: tuple[str, ...]
    attributes: dict[str, int]
    state: np.ndarray
    trans: np.ndarray

    @classmethod
    def from_bytes(cls, data: bytes) -> ModelWeights:
        """Parse a model file's bytes; :class:`ModelFormatError` when they are not one."""
        if len(data) < _HEADER.size:
            raise ModelFormatError("incomplete header")
        (magic, size, mtype, _version, _nf, n_labels, n_attrs, off_feat, off_labels, off_attrs,
         _off_lrefs, _off_arefs) = _HEADER.unpack_from(data, 0)
        if magic != b"lCRF" or mtype != b"FOMC":
            raise ModelFormatError("not a CRFsuite CRF model")
        if size != len(data):
            raise ModelFormatError(f"size {len(data)} differs from the header's {size}")
        labels = _cqdb_strings(data, off_labels, n_labels)
        attrs = _cqdb_strings(data, off_attrs, n_attrs)
        try:
            chunk, _csize, n_feat = _CHUNK.unpack_from(data, off_feat)
        except struct.error:
            raise ModelFormatError("truncated feature table") from None
        start = off_feat + _CHUNK.size
        if chunk != b"FEAT" or start + n_feat * _FEATURE.itemsize > len(data):
            raise ModelFormatError("bad feature table")
        feats = np.frombuffer(data, dtype=_FEATURE, count=n_feat, offset=start)
        state = np.zeros((n_attrs, n_labels))
        trans = np.zeros((n_labels, n_labels))
        st = feats[feats["type"] == _FT_STATE]
        tr = feats[feats["type"] == _FT_TRANS]
        if (len(st) + len(tr) != n_feat or (st["src"] >= n_attrs).any()
                or (st["dst"] >= n_labels).any() or (tr["src"] >= n_labels).any()
                or (tr["dst"] >= n_labels).any()):
            raise ModelFormatError("bad feature entry")
        state[st["src"], st["dst"]] = st["weight"]
        trans[tr["src"], tr["dst"]] = tr["weight"]
        return cls(tuple(labels), {a: i for i, a in enumerate(attrs)}, state, trans)


@dataclass(frozen=True)
class LabelStructure:
    """What θ and β need to know of each label of the alphabet, as integer arrays.

    Task sets get ids (``0`` is ``∅``); ``cur[y]``/``nxt[y]`` are the ids of label ``y``'s
    current and next sets, ``single[y]`` says its current set has one task."""

    cur: np.ndarray
    nxt: np.ndarray
    single: np.ndarray
    cur_nonempty: np.ndarray
    nxt_nonempty: np.ndarray
    n_sets: int

    @classmethod
    def from_keys(cls, keys: Sequence[str]) -> LabelStructure:
        """From label keys such as ``START/COLLECT`` (see ``LabelPair.key``)."""
        ids: dict[frozenset[str], int] = {frozenset(): 0}
        cur, nxt, single = [], [], []
        for key in keys:
            lp = LabelPair.from_key(key)
            cur.append(ids.setdefault(lp.current, len(ids)))
            nxt.append(ids.setdefault(lp.next, len(ids)))
            single.append(len(lp.current) == 1)
        c = np.array(cur, dtype=np.intp)
        n = np.array(nxt, dtype=np.intp)
        return cls(c, n, np.array(single, dtype=bool), c != 0, n != 0, len(ids))


def _flatten(item: dict) -> Iterable[tuple[str, Any]]:
    """The ``(attribute, value)`` pairs of a dict item, exactly as pycrfsuite reads it:
    ``{k: "v"}`` is ``("k:v", 1.0)``; a nested dict, list or set under ``k`` prefixes its own
    attributes with ``"k:"``."""
    for key, value in item.items():
        if isinstance(value, str):
            yield f"{key}:{value}", 1.0
        elif isinstance(value, dict):
            for sub, v in _flatten(value):
                yield f"{key}:{sub}", v
        elif isinstance(value, list | set):
            for sub in value:
                yield f"{key}:{sub}", 1.0
        else:
            yield key, value


def _readonly(*arrays: np.ndarray) -> None:
    for a in arrays:
        a.flags.writeable = False


class SuffixMessages:
    """Backward Viterbi messages of a suffix of ``n`` items: ``best[y]`` is the best score
    of the suffix after an item labelled ``y``; ``args[t][y]`` the best label of item ``t``
    after label ``y`` at item ``t - 1`` (the previous item for ``t = 0``); ``theta[y]`` the
    number of items with a non-empty current set on that best path after ``y`` (what
    :meth:`PrefixState.finish_theta` needs). Not to be changed (the arrays are read-only):
    suffixes that share their ends share their messages. A plain class with slots, as
    search builds one per rollout step."""

    __slots__ = ("n", "best", "_args", "theta", "_after")

    def __init__(self, n: int, best: np.ndarray, args: list[list[int]], theta: np.ndarray,
                 after: SuffixMessages | None = None):
        self.n = n
        self.best = best
        #: the first items' best labels; the rest are ``after``'s (a suffix built by
        #: :meth:`ViterbiDecoder.prepend_messages` shares its tail's instead of copying it)
        self._args = args
        self.theta = theta
        self._after = after

    @property
    def args(self) -> list[list[int]]:
        """Per item, its best label after each label of the item before it."""
        out: list[list[int]] = []
        node: SuffixMessages | None = self
        while node is not None:
            out.extend(a if isinstance(a, list) else a.tolist() for a in node._args)
            node = node._after
        return out

    def path(self, before: int) -> list[int]:
        """The suffix's labels after label ``before`` (``O(n)``)."""
        out = []
        y = before
        node: SuffixMessages | None = self
        while node is not None:
            for a in node._args:
                y = int(a[y])
                out.append(y)
            node = node._after
        return out


class PrefixState:
    """The Viterbi decoding of a prefix ``a_0 … a_t`` of items, for planning.

    Not to be changed (its arrays are read-only), so search nodes can share it. ``delta[y]``
    is the best score of a labelling of the prefix that ends with label ``y``; ``back`` the
    backpointers of the last item (``None`` for the first); the other arrays are the
    per-last-label summary described in the module docstring. A plain class with slots,
    as :class:`SuffixMessages` (search builds one per node and candidate: a frozen
    dataclass's constructor took five times as long).

    ``fixed``, ``cond``, ``tail``, ``counts``: the β summary; None in a θ-only state
    (:meth:`ViterbiDecoder.start` with ``beta=False``), which gives θ̂ alone
    (:meth:`finish_theta`) for a quarter of the work.
    """

    __slots__ = ("decoder", "n", "delta", "back", "parent", "theta_count", "fixed", "cond",
                 "tail", "counts")

    def __init__(self, decoder: ViterbiDecoder, n: int, delta: np.ndarray,
                 back: np.ndarray | None, parent: PrefixState | None,
                 theta_count: np.ndarray, fixed: np.ndarray | None, cond: np.ndarray | None,
                 tail: np.ndarray | None, counts: np.ndarray | None):
        self.decoder = decoder
        self.n = n
        self.delta = delta
        self.back = back
        self.parent = parent
        self.theta_count = theta_count
        self.fixed = fixed
        self.cond = cond
        self.tail = tail
        self.counts = counts

    def __repr__(self) -> str:
        return f"PrefixState(n={self.n}, beta={self.counts is not None})"

    def extend(self, item: Item) -> PrefixState:
        """The state after one more item (``O(L²)``, independent of the prefix length)."""
        return self.extend_scores(self.decoder.state_scores([item])[0])

    def extend_scores(self, scores: np.ndarray) -> PrefixState:
        """:meth:`extend` with the item's label scores already computed (a row of
        :meth:`ViterbiDecoder.state_scores`; planners can cache those of state-free
        items)."""
        d = self.decoder
        lab = d.structure
        s = d.trans_t + self.delta          # s[to, from]
        p = s.argmax(1)
        ar = d.arange
        delta = s[ar, p] + scores
        theta_count = self.theta_count[p] + lab.cur_nonempty
        if self.counts is None:  # θ only
            _readonly(delta, p, theta_count)
            return PrefixState(d, self.n + 1, delta, p, self, theta_count, None, None, None,
                               None)
        fixed = self.fixed[p]
        cond = self.cond[p]
        tail = self.tail[p]
        counts = self.counts[p]
        change = lab.cur[p] != lab.cur
        fixed = fixed + np.where(change, counts[ar, lab.cur], 0)
        cond = cond + np.where(change & lab.cur_nonempty, tail, 0)
        counts[change] = 0
        tail = np.where(change | lab.nxt_nonempty, 0, tail)
        cond = np.where(lab.nxt_nonempty, 0, cond)
        counts[ar, lab.nxt] += lab.single
        tail = tail + (lab.single & ~lab.nxt_nonempty)
        _readonly(delta, p, theta_count, fixed, cond, tail, counts)
        return PrefixState(d, self.n + 1, delta, p, self, theta_count, fixed, cond, tail, counts)

    def extend_many(self, items: Iterable[Item]) -> PrefixState:
        """The state after appending all ``items`` in order."""
        state = self
        for item in items:
            state = state.extend(item)
        return state

    def _suffix_path(self, scores: np.ndarray) -> tuple[int, list[int]]:
        """The label of the prefix's last item and the suffix's labels in the Viterbi
        decoding of ``prefix + suffix`` (``scores``: the suffix's state scores)."""
        d = self.decoder
        if len(scores) == 0:
            return int(self.delta.argmax()), []
        delta = self.delta
        backs = []
        trans_t, ar = d.trans_t, d.arange
        for row in scores:
            s = trans_t + delta
            p = s.argmax(1)
            backs.append(p)
            delta = s[ar, p] + row
        y = int(delta.argmax())
        path = [y]
        for p in reversed(backs[1:]):
            y = int(p[y])
            path.append(y)
        path.reverse()
        return int(backs[0][path[0]]), path

    def finish_messages(self, suffix: SuffixMessages) -> tuple[float, float]:
        """``(θ̂, β̂)`` of ``prefix + suffix`` from the suffix's backward messages
        (:meth:`ViterbiDecoder.suffix_messages`): ``O(L)`` to join them with the prefix plus
        ``O(len(suffix))`` to count. Many prefixes can share one suffix's messages (the
        same relaxed plan after different nodes), which is what FF-EXPD caches. Gives the
        same labelling as :meth:`finish_scores` except, at most, between exactly tied
        labellings."""
        last = int((self.delta + suffix.best).argmax())
        return self.decoder._finish(self, last, suffix.path(last))

    def finish_theta(self, suffix: SuffixMessages | None = None) -> float:
        """``θ̂`` alone of ``prefix + suffix`` (the labelling of :meth:`finish_messages`;
        None: of the prefix alone), in ``O(L)``: the suffix's messages count its explicable
        items."""
        if suffix is None:
            last = int(self.delta.argmax())
            return int(self.theta_count[last]) / (self.n - 1) if self.n > 1 else 1.0
        last = int((self.delta + suffix.best).argmax())
        n_actions = self.n + suffix.n - 1
        return (int(self.theta_count[last]) + int(suffix.theta[last])) / n_actions \
            if n_actions else 1.0

    def finish(self, suffix: Sequence[Item] = ()) -> tuple[float, float]:
        """``(θ̂, β̂)`` of the Viterbi labelling of ``prefix + suffix``, in
        ``O(len(suffix))``."""
        return self.finish_scores(self.decoder.state_scores(list(suffix)))

    def finish_scores(self, scores: np.ndarray) -> tuple[float, float]:
        """:meth:`finish` with the suffix's label scores already computed (an
        ``(m, L)`` array, e.g. rows of :meth:`ViterbiDecoder.state_scores` stacked)."""
        rows = np.asarray(scores, dtype=float).reshape(-1, self.decoder.n_labels)
        last, path = self._suffix_path(rows)
        return self.decoder._finish(self, last, path)

    def labels(self, suffix: Sequence[Item] = ()) -> list[str]:
        """The full Viterbi labelling of ``prefix + suffix`` (``O(total length)``; for
        checks and display, not for search)."""
        last, path = self._suffix_path(self.decoder.state_scores(list(suffix)))
        idx = [last]
        state: PrefixState = self
        y = last
        while state.back is not None:
            y = int(state.back[y])
            idx.append(y)
            state = state.parent  # type: ignore[assignment]
        idx.reverse()
        names = self.decoder.labels
        return [names[i] for i in idx + path]


class ScoreMemo(dict):
    """The label scores a decoder keeps for feature extractors (``memo[key] = scores``,
    keys of the extractors' own making, e.g. ``(extractor name, step key)``): a dict that
    forgets everything when it holds :attr:`max_size` entries and another one comes."""

    __slots__ = ()
    #: the most entries kept
    max_size = 200_000

    def __setitem__(self, key: Any, value: np.ndarray) -> None:
        if len(self) >= self.max_size and key not in self:
            self.clear()
        super().__setitem__(key, value)


class ViterbiDecoder:
    """Labels item sequences with a CRFsuite model's weights (same result as
    ``pycrfsuite.Tagger.tag``), fully or incrementally (:class:`PrefixState`)."""

    def __init__(self, weights: ModelWeights):
        self.weights = weights
        self.labels: tuple[str, ...] = weights.labels
        self.attributes = weights.attributes
        self.state = weights.state
        self.trans = weights.trans
        self.n_labels = len(self.labels)
        self.arange = np.arange(self.n_labels)
        self.trans_t = np.ascontiguousarray(self.trans.T)   # [to, from]
        self._zero_row = len(self.state)
        self._state_ext = np.vstack([self.state, np.zeros((1, self.n_labels))])
        self._zero_best = np.zeros(self.n_labels)
        _readonly(self.state, self.trans, self.trans_t, self.arange, self._state_ext,
                  self._zero_best)
        #: label scores that feature extractors keep between calls, by their own keys
        #: (:meth:`explicable.features.Featurizer.step_scores`); bounded
        self.memo = ScoreMemo()

    @cached_property
    def structure(self) -> LabelStructure:
        """θ/β view of the labels (needs label keys in ``LabelPair.key`` form)."""
        return LabelStructure.from_keys(self.labels)

    @cached_property
    def _nonempty(self) -> np.ndarray:
        """Per label, 1 when its current set is non-empty (as integers)."""
        return self.structure.cur_nonempty.astype(np.int64)

    @classmethod
    def from_model_bytes(cls, data: bytes) -> ViterbiDecoder:
        """A decoder for a CRFsuite model file's bytes."""
        return cls(ModelWeights.from_bytes(data))

    # -- scores -------------------------------------------------------------------------
    def _encode(self, items: Iterable[Item]) -> tuple[list[list[int]], list[list[Any]]]:
        """Per item: the model rows of its attributes (the zero row for attributes the
        model does not know) and their values, in the item's order."""
        get = self.attributes.get
        zero = self._zero_row
        ids: list[list[int]] = []
        vals: list[list[Any]] = []
        for item in items:
            if isinstance(item, dict):
                if _NUMERIC.issuperset(map(type, item.values())):
                    ids.append(list(map(get, item, repeat(zero))))
                    vals.append(list(item.values()))
                else:
                    pairs = list(_flatten(item))
                    ids.append([get(k, zero) for k, _ in pairs])
                    vals.append([v for _, v in pairs])
            else:
                keys = item if isinstance(item, list | tuple) else list(item)
                ids.append(list(map(get, keys, repeat(zero))))
                vals.append([1.0] * len(keys))
        return ids, vals

    def state_scores(self, items: Sequence[Item]) -> np.ndarray:
        """``(len(items), L)``: the score of each label at each item, summed over the
        item's attributes in the item's order (CRFsuite's order, so bit-identical)."""
        ids, vals = self._encode(items)
        n = len(ids)
        width = max(map(len, ids), default=0)
        if width == 0:
            return np.zeros((n, self.n_labels))
        # pad each item to ``width`` attributes with the all-zero row and lay the block out
        # as (width, n, L): summing over axis 0 adds the attribute rows in order, as
        # CRFsuite does (np.add.reduceat would not: it sums in blocks)
        zero = self._zero_row
        lengths = np.fromiter(map(len, ids), dtype=np.intp, count=n)
        total = int(lengths.sum())
        seg = np.repeat(np.arange(n), lengths)
        slot = (np.arange(total) - np.repeat(np.cumsum(lengths) - lengths, lengths)) * n + seg
        flat_ids = np.fromiter(chain.from_iterable(ids), dtype=np.intp, count=total)
        flat_vals = np.fromiter(chain.from_iterable(vals), dtype=float, count=total)
        flat_vals[flat_ids == zero] = 0.0   # unknown attributes add nothing, whatever value
        idx = np.full(width * n, zero)
        idx[slot] = flat_ids
        val = np.zeros(width * n)
        val[slot] = flat_vals
        block = self._state_ext[idx.reshape(width, n)] * val.reshape(width, n, 1)
        return block.sum(axis=0)

    def attribute_rows(self, names: Iterable[str]) -> np.ndarray:
        """``(n, L)``: the label scores of each attribute with value 1 (zeros for
        attributes the model does not know)."""
        get, zero = self.attributes.get, self._zero_row
        return self._state_ext[[get(k, zero) for k in names]]

    def item_scores(self, item: dict[str, float]) -> np.ndarray:
        """The label scores of one item with numeric values (a fast path for search; the
        sum runs in another order than CRFsuite's, so it may differ in the last bits)."""
        get, zero = self.attributes.get, self._zero_row
        rows = self._state_ext[[get(k, zero) for k in item]]
        return np.asarray(list(item.values()), dtype=float) @ rows

    def suffix_messages(self, scores: np.ndarray) -> SuffixMessages:
        """The backward Viterbi messages of a suffix with label scores ``scores``
        (``(m, L)``): for each label of the item before it, the best score of the suffix,
        and each item's best label given the one before (see
        :meth:`PrefixState.finish_messages`)."""
        rows = np.asarray(scores, dtype=float).reshape(-1, self.n_labels)
        trans = self.trans                    # trans[from, to]
        ar = self.arange
        best = np.zeros(self.n_labels)
        theta = np.zeros(self.n_labels, dtype=np.int64)
        nonempty = self.structure.cur_nonempty
        args = []
        for row in rows[::-1]:
            s = trans + (row + best)          # s[prev, y]
            a = s.argmax(1)
            args.append(a.tolist())
            best = s[ar, a]
            theta = nonempty[a] + theta[a]
        args.reverse()
        _readonly(best, theta)
        return SuffixMessages(len(rows), best, args, theta)

    def prepend_messages(self, row: np.ndarray, after: SuffixMessages | None
                         ) -> SuffixMessages:
        """The backward messages of ``[item] + suffix`` from the item's label scores
        ``row`` and the suffix's messages ``after`` (None: an empty suffix): one backward
        Viterbi step, so suffixes that share their ends (plans descending the same distance
        table) are built in ``O(L²)`` per item. Same result as :meth:`suffix_messages` on
        the stacked rows."""
        if after is None:
            s = self.trans + np.asarray(row, dtype=float)            # s[prev, y]
        else:
            if type(row) is not np.ndarray:
                row = np.asarray(row, dtype=float)
            s = self.trans + (row + after.best)
        a = s.argmax(1)
        nb = s[self.arange, a]
        # (one gather of the per-label sums rather than two gathers and a sum: same integers)
        theta = self._nonempty[a] if after is None else (self._nonempty + after.theta)[a]
        nb.flags.writeable = theta.flags.writeable = False
        # (the label array is read by :meth:`SuffixMessages.path` only: kept as it is)
        a.flags.writeable = False
        if after is None:
            return SuffixMessages(1, nb, [a], theta)
        return SuffixMessages(after.n + 1, nb, [a], theta, after)

    # -- full decoding ------------------------------------------------------------------
    def decode_indices(self, items: Sequence[Item]) -> list[int]:
        """The Viterbi label indices (into :attr:`labels`) of an item sequence."""
        scores = self.state_scores(items)
        n = len(scores)
        if n == 0:
            return []
        trans_t, ar = self.trans_t, self.arange
        delta = scores[0]
        backs = np.empty((n, self.n_labels), dtype=np.intp)
        for t in range(1, n):
            s = trans_t + delta
            p = s.argmax(1)
            backs[t] = p
            delta = s[ar, p] + scores[t]
        y = int(delta.argmax())
        path = [y]
        for t in range(n - 1, 0, -1):
            y = int(backs[t, y])
            path.append(y)
        path.reverse()
        return path

    def decode(self, items: Sequence[Item]) -> list[str]:
        """The Viterbi label sequence (label keys) of an item sequence."""
        names = self.labels
        return [names[i] for i in self.decode_indices(items)]

    def measures(self, items: Sequence[Item]) -> tuple[float, float]:
        """``(θ̂, β̂)`` of the Viterbi labelling of ``items`` (``items[0]`` is ``a_0``)."""
        items = list(items)
        if not items:
            raise ValueError("an item sequence has at least the item of a_0")
        return self.start(items[0]).finish(items[1:])

    # -- incremental decoding -------------------------------------------------------------
    def start(self, item: Item, beta: bool = True) -> PrefixState:
        """The state after the first item (``a_0``); ``beta=False``: a θ-only state (its
        extensions skip the β summary; only :meth:`PrefixState.finish_theta` and
        :meth:`PrefixState.labels` then apply)."""
        lab = self.structure
        L = self.n_labels
        delta = self.state_scores([item])[0]
        zeros = np.zeros(L, dtype=np.int64)
        if not beta:
            theta_count = zeros
            _readonly(delta, theta_count)
            return PrefixState(self, 1, delta, None, None, theta_count, None, None, None, None)
        counts = np.zeros((L, lab.n_sets), dtype=np.int64)
        counts[self.arange, lab.nxt] += lab.single
        tail = (lab.single & ~lab.nxt_nonempty).astype(np.int64)
        theta_count, fixed, cond = zeros.copy(), zeros.copy(), zeros.copy()
        _readonly(delta, theta_count, fixed, cond, tail, counts)
        return PrefixState(self, 1, delta, None, None, theta_count, fixed, cond, tail, counts)

    def prefix(self, items: Sequence[Item]) -> PrefixState:
        """The state after a non-empty prefix of items."""
        items = list(items)
        if not items:
            raise ValueError("a prefix has at least the item of a_0")
        return self.start(items[0]).extend_many(items[1:])

    def decode_with_suffix(self, state: PrefixState, suffix: Sequence[Item]) -> tuple[float, float]:
        """``(θ̂, β̂)`` of the Viterbi labelling of ``prefix + suffix`` (see
        :meth:`PrefixState.finish`)."""
        if state.decoder is not self:
            raise ValueError("the prefix state belongs to another decoder")
        return state.finish(suffix)

    def _finish(self, state: PrefixState, last: int, path: list[int]) -> tuple[float, float]:
        if state.counts is None:
            raise ValueError("a θ-only prefix state has no β (start it with beta=True)")
        lab = self.structure
        cur, nxt = lab.cur, lab.nxt
        single = lab.single
        theta_count = int(state.theta_count[last])
        fixed = int(state.fixed[last])
        cond = int(state.cond[last])
        tail = int(state.tail[last])
        row = state.counts[last]
        counts = {int(s): int(row[s]) for s in np.flatnonzero(row)}
        prev = last
        for y in path:
            c = int(cur[y])
            if c:
                theta_count += 1
            if c != cur[prev]:
                fixed += counts.get(c, 0)
                if c:
                    cond += tail
                counts = {}
                tail = 0
            nx = int(nxt[y])
            if nx:
                cond = 0
                tail = 0
            if single[y]:
                counts[nx] = counts.get(nx, 0) + 1
                if not nx:
                    tail += 1
            prev = y
        total = fixed + cond
        if single[prev]:
            total += counts.get(int(cur[prev]), 0) + tail
        n_items = state.n + len(path)
        n_actions = n_items - 1
        theta = theta_count / n_actions if n_actions else 1.0
        return theta, total / n_items
