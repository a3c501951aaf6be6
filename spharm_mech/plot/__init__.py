"""Figures of SH shapes (PNG, Agg): angular (θ, φ) maps, 3D views by field, activity maps."""
