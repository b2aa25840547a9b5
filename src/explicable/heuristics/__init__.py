"""Heuristics over grounded tasks: h^max/h^add/h^FF (relaxed), unit-cost relaxed layers,
exact distance tables."""
