"""Time stepping policies."""
