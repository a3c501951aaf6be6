"""Figures of SH shapes: angular (θ, φ) maps and 3D views coloured by a field (PNG, Agg)."""
