"""domains/blocks."""
