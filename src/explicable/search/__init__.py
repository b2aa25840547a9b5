"""Planners: FF (EHC + helpful actions + GBFS fallback), FF-EXPD, A*, Fast Downward."""
