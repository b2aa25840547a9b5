"""Explanations and balancing: the differences between the agent's model and the
human's as edits (:mod:`.models`), explanations by model reconciliation (:mod:`.reconcile`)
and the balanced planner that weighs acting explicably against explaining (:mod:`.balanced`).
"""
