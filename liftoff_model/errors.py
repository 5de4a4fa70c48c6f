"""The project's one error hierarchy, and the one way a command-line tool reports a user error.

Every error a user can cause (a bad trailer value, a corrupt bag, a topic that is not in the
bag, a bad node parameter) is a :class:`LiftoffError`; the tools print it as one line with
:func:`report` and exit 2, never with a traceback.  Messages name the field, not the flag.
"""

from __future__ import annotations

import sys
from typing import TextIO

__all__ = ["EXIT_USER_ERROR", "LiftoffError", "report"]

#: Exit code of every tool for a user error.
EXIT_USER_ERROR = 2


class LiftoffError(Exception):
    """Base of the project's user-facing errors (config, bag, replay, node start-up)."""


def report(prog: str, error: BaseException | str, stream: TextIO | None = None) -> int:
    """Print ``PROG: error: MESSAGE`` (one line, whitespace folded); return the exit code 2."""
    text = " ".join(str(error).split())
    print(f"{prog}: error: {text}", file=stream or sys.stderr)
    return EXIT_USER_ERROR
