"""Particles: the domain (open/periodic box), initial layouts, and neighbour search."""
