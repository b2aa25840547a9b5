"""The results schema of ``explicable reproduce`` (``interfaces.md``) and a checker.

:data:`KEYS` lists, per experiment, the exact keys of one row (E1-E4 and E8_balanced:
lists of rows; E6 and E8: one object). Values are numbers, or null where a number cannot be computed (for example a
p value with fewer than two samples, or a mean over no kept problems).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

SETTINGS_KEYS = ("quick", "seed", "jobs")
E1_KEYS = ("k", "n", "n_skipped", "theta_ratio_mean", "theta_ratio_std", "beta_ratio_mean",
           "beta_ratio_std", "label_accuracy")
E2_KEYS = ("k", "n_goals", "expd_theta", "rand_theta", "oracle_theta", "p_theta",
           "expd_beta", "rand_beta", "oracle_beta", "p_beta")
E3_KEYS = ("trial", "n", "ff_theta", "expd_theta", "p_theta", "ff_beta", "expd_beta",
           "p_beta", "ff_steps", "expd_steps", "ff_time_s", "expd_time_s", "oracle_theta",
           "oracle_beta",
           # OPT, one random optimal plan for G', and FF-EXPD's paired test against it
           "opt_theta", "opt_beta", "p_opt_theta", "p_opt_beta",
           # the oracle ladder: θ's rungs exact (a complete search over the plans within
           # the bound: rover_bound), β's K*'s lower bounds (``_lb``), K*'s θ beside them
           "oracle_all_theta", "oracle_all_beta_lb", "oracle_all_plans", "oracle_all_capped",
           "oracle_q125_theta", "oracle_q125_beta_lb", "oracle_q125_cost_ratio",
           "oracle_q125_plans", "oracle_q125_capped", "p_all_theta", "p_q125_theta",
           "kstar_all_theta", "kstar_q125_theta", "kstar_q125_plans", "exact_states",
           "exact_time_s",
           # top-k + EXPD-SELECT (K*)
           "expd_cost_ratio", "topk_theta", "topk_beta", "p_topk_theta",
           "p_topk_beta", "topk_steps", "topk_cost_ratio", "topk_time_s")
E6_KEYS = ("n_problems", "opt_explicable_share", "expd_explicable_share", "opt_theta",
           "expd_theta", "p_theta", "opt_cost", "expd_cost",
           # plain FF (unit costs: the human's model) and FF-EXPD's paired test against it
           "ff_explicable_share", "ff_theta", "p_ff_theta", "ff_cost")
#: E9: other observers, one row per observer, training size, annotators and features;
#: and the planners judged by each observer
E9_KEYS = ("observer", "n_train", "annotators", "features", "chosen", "mode", "accuracy",
           "ceiling", "gap", "theta_ratio_mean", "theta_ratio_std", "beta_ratio_mean",
           "beta_ratio_std", "train_s")
E9_PLANNING_KEYS = ("observer", "n_train", "n_problems", "expd_select_theta", "rand_theta",
                    "oracle_theta", "ff_theta", "ffexpd_theta", "p_ffexpd_ff")
#: E8: explanations, balancing, obfuscation; and the balanced planner's rows
E8_KEYS = ("blocks_n", "blocks_size_mean", "blocks_size_max", "blocks_differences_mean",
           "blocks_time_mean_s", "blocks_time_max_s", "blocks_verified", "rover_n",
           "rover_hidden_mean", "rover_size_mean", "rover_size_max",
           "rover_differences_mean", "rover_time_mean_s", "rover_time_max_s",
           "rover_verified", "obf_n", "ff_theta", "obf_theta", "p_theta", "ff_beta",
           "obf_beta", "p_beta", "ff_steps", "obf_steps", "obf_guard_ff")
E8_BALANCED_KEYS = ("explanation_cost", "blocks_explain", "blocks_score", "rover_explain",
                    "rover_score")

#: E7: per domain and k, E1's numbers (and the ablation's without exact
#: distances); per domain, the synthesis comparison
E7_PREDICTION_KEYS = ("domain", *E1_KEYS, "test_theta", "relaxed_theta_ratio_mean",
                      "relaxed_theta_ratio_std", "relaxed_beta_ratio_mean",
                      "relaxed_beta_ratio_std", "relaxed_label_accuracy")
E7_SYNTHESIS_KEYS = (
    "domain", "n", "ff_theta", "expd_theta", "relaxed_theta", "p_theta", "p_relaxed_theta",
    "ff_beta", "expd_beta", "relaxed_beta", "p_beta", "ff_steps", "expd_steps",
    "relaxed_steps", "ff_cost", "expd_cost", "relaxed_cost", "ff_time_s", "expd_time_s",
    "relaxed_time_s", "n_oracle", "optimal_cost", "opt_theta", "opt_beta", "p_opt_theta",
    "p_opt_beta", "oracle_theta", "oracle_beta",
    "oracle_all_theta", "oracle_all_beta", "oracle_capped", "expd_theta_on_oracle",
    "p_theta_oracle", "exact_share", "compressed_share", "rollout_share", "fallbacks",
    # the progress features' exact tables: per goal group too, the largest, the limit
    "group_exact_share", "exact_states_max", "exact_limit",
    # the 1.25x oracle rung and top-k + EXPD-SELECT from K*, over n_kstar problems
    "n_kstar", "kstar_plans", "kstar_capped", "kstar_timeouts", "oracle_q125_theta_lb",
    "oracle_q125_beta_lb", "oracle_q125_plans", "oracle_q125_cost_ratio", "oracle_q125_capped",
    "expd_theta_on_kstar", "expd_cost_ratio", "p_theta_q125", "topk_theta", "topk_beta",
    "p_topk_theta", "p_topk_beta", "topk_steps", "topk_cost", "topk_cost_ratio",
    "topk_time_s", "topkb_theta", "topkb_beta", "p_topkb_beta", "topkb_cost_ratio")

#: experiment -> (row keys, is a list of rows)
KEYS: dict[str, tuple[tuple[str, ...], bool]] = {
    "E1": (E1_KEYS, True), "E2": (E2_KEYS, True), "E3": (E3_KEYS, True),
    "E4": (E3_KEYS, True), "E6": (E6_KEYS, False),
    "E7": (E7_SYNTHESIS_KEYS, True), "E7_prediction": (E7_PREDICTION_KEYS, True),
    "E8": (E8_KEYS, False), "E8_balanced": (E8_BALANCED_KEYS, True),
    "E9": (E9_KEYS, True), "E9_planning": (E9_PLANNING_KEYS, True),
}
#: integer-valued keys (never null)
INTEGER_KEYS = {"k", "n", "n_skipped", "n_train", "annotators", "n_goals", "trial", "n_problems", "oracle_all_capped",
                "n_oracle", "oracle_capped", "fallbacks", "n_kstar", "kstar_capped",
                "kstar_timeouts", "oracle_q125_capped", "exact_limit"}
#: string-valued keys (never null)
STRING_KEYS = {"domain", "observer", "features", "chosen", "mode"}


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _check_row(where: str, row: Any, keys: tuple[str, ...], errors: list[str]) -> None:
    if not isinstance(row, dict):
        errors.append(f"{where}: expected an object")
        return
    if tuple(sorted(row)) != tuple(sorted(keys)):
        missing = sorted(set(keys) - set(row))
        extra = sorted(set(row) - set(keys))
        errors.append(f"{where}: keys differ (missing {missing}, extra {extra})")
    for k in keys:
        if k not in row:
            continue
        v = row[k]
        if k in STRING_KEYS:
            if not isinstance(v, str):
                errors.append(f"{where}.{k}: expected a string, not {v!r}")
        elif k in INTEGER_KEYS:
            if not (isinstance(v, int) and not isinstance(v, bool)):
                errors.append(f"{where}.{k}: expected an integer, not {v!r}")
        elif v is not None and not _is_number(v):
            errors.append(f"{where}.{k}: expected a number or null, not {v!r}")
        elif k.startswith("p_") and v is not None and not 0.0 <= v <= 1.0:
            errors.append(f"{where}.{k}: a p value must be in [0, 1], not {v!r}")


def check_results(obj: Any,
                  keys: Mapping[str, tuple[tuple[str, ...], bool]] | None = None) -> list[str]:
    """The ways ``obj`` differs from the results schema (empty when it conforms).
    ``keys``: experiment -> (row keys, is a list of rows); default :data:`KEYS` (E1-E6;
    ``reproduce`` passes :func:`explicable.experiments.registry.schema`)."""
    keys = KEYS if keys is None else keys
    errors: list[str] = []
    if not isinstance(obj, dict):
        return ["results: expected an object"]
    extra = sorted(set(obj) - {"settings", *keys})
    if extra:
        errors.append(f"results: unknown top-level keys {extra}")
    s = obj.get("settings")
    if not isinstance(s, dict) or tuple(sorted(s)) != tuple(sorted(SETTINGS_KEYS)):
        errors.append(f"settings: expected exactly the keys {list(SETTINGS_KEYS)}")
    else:
        if not isinstance(s["quick"], bool):
            errors.append("settings.quick: expected a boolean")
        for k in ("seed", "jobs"):
            if not isinstance(s[k], int) or isinstance(s[k], bool):
                errors.append(f"settings.{k}: expected an integer")
    for name, (row_keys, is_list) in keys.items():
        if name not in obj:
            continue
        v = obj[name]
        if is_list:
            if not isinstance(v, list):
                errors.append(f"{name}: expected a list of rows")
                continue
            for i, row in enumerate(v):
                _check_row(f"{name}[{i}]", row, row_keys, errors)
        else:
            _check_row(name, v, row_keys, errors)
    return errors
