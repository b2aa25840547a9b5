"""Planners: FF (EHC + helpful actions + GBFS fallback), A*, Fast Downward."""
