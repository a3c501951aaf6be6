# Shared helpers for the rules. No heavy imports here: every cluster job re-parses the Snakefile.
from importlib.metadata import version as _pkg_version

PACKAGE_VERSION = _pkg_version("spharm-mech")


wildcard_constraints:
    sample=r"[A-Za-z0-9_\-]+",
