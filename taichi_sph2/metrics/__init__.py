"""Error metrics (NumPy only)."""
