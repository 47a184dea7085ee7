"""Exact solutions (NumPy only, no Taichi)."""
