"""Run-directory contract: metrics.csv (one row per evaluation), result.json."""
