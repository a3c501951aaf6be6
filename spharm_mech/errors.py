"""Project-wide error types.

:class:`InputError` is raised for bad user input (missing or malformed files,
NaN coordinates, too few or duplicate points, degenerate geometry, ...). Its
message is one line that names the offending file (or source) and the
problem, so command-line faces can print it verbatim without a traceback.
"""

from __future__ import annotations


class InputError(ValueError):
    """Bad input data; the message is one line naming the file and the problem."""

    def __str__(self) -> str:
        # text quoted from a file (a header, a value) may hold line breaks: shown escaped,
        # so the message stays one line whatever the input
        return super().__str__().replace("\r", "\\r").replace("\n", "\\n")
