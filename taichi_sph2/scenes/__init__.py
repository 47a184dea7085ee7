"""Scenes: initial layouts plus the loop that drives them."""
