"""User-facing errors.

Every error a user can provoke with bad input is a :class:`SymsphError`
(a ``ValueError``) whose message is one line; the command-line entry points
print that line and exit non-zero instead of showing a traceback.
"""

import difflib

__all__ = ["SymsphError", "UnknownNameError", "KernelError", "SchemeError", "DomainError", "ResourceError"]


class SymsphError(ValueError):
    """Base class of all errors caused by bad user input."""


class UnknownNameError(SymsphError, KeyError):
    """An unknown kernel or scheme name; the message lists the valid ones."""

    def __init__(self, kind, name, valid):
        self.kind, self.name, self.valid = kind, name, tuple(valid)
        close = difflib.get_close_matches(str(name), [str(v) for v in self.valid], n=1, cutoff=0.6)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        super().__init__(f"unknown {kind} {name!r}{hint}; valid {kind}s: {', '.join(map(str, self.valid))}")

    def __str__(self):  # KeyError would otherwise quote the message
        return self.args[0]


class KernelError(SymsphError):
    """A kernel definition that is not an admissible SPH kernel."""


class SchemeError(SymsphError):
    """A scheme declaration the lattice derivation cannot handle."""


class DomainError(SymsphError):
    """Parameters outside the domain of the dispersion relation (phi, K) or of a function."""


class ResourceError(SymsphError):
    """Work refused before it starts: its estimated memory or time exceeds the budget."""
