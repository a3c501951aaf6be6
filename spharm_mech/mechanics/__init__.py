"""Thin-shell mechanics on SH surfaces: energy, constraints, optimisation."""
