"""Explicable plan synthesis and selection: FF-EXPD, its rollouts, EXPD/RAND/ORACLE-SELECT."""
