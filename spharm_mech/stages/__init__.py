"""Stage wrappers: paths in, paths out, parameters as plain data (layer 4 of DESIGN.md §2)."""
