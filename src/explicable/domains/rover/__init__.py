"""domains/rover."""
