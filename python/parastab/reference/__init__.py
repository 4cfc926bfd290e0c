"""Pure-Python reference implementation (temporary stub)."""
