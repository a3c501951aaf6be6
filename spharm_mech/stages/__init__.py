"""Stage wrappers: paths in, paths out, parameters as plain data.

The layer between the stage packages and the two faces (CLI, workflow): see
docs/architecture.md, "Layers".
"""
