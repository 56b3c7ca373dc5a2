"""What every console script shares: one-line errors, exit statuses, warnings as one line."""

from __future__ import annotations

import argparse
import sys
import warnings

from ..core.errors import SymsphError

__all__ = ["Parser", "guarded"]


class Parser(argparse.ArgumentParser):
    """``argparse`` with one-line errors and exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def guarded(prog, work):
    """Run ``work()``; a user error prints one line and gives exit status 2, Ctrl-C 130.
    Warnings raised by the work are printed as one line each.

    Returns ``(status, value)``; ``status`` is ``None`` when ``work`` succeeded.
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            value = work()
            status = None
        except SymsphError as exc:
            print(f"{prog}: error: {exc}", file=sys.stderr)
            status, value = 2, None
        except KeyboardInterrupt:
            print(f"{prog}: interrupted", file=sys.stderr)
            status, value = 130, None
    for w in caught:
        print(f"{prog}: warning: {str(w.message).splitlines()[0]}", file=sys.stderr)
    return status, value
