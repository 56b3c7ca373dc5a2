"""The API's value convention, in one place (see the developer notes).

A float evaluator given scalars returns a Python ``float`` (or ``complex``), given arrays an
``ndarray``; results at ``precision=`` digits are mpmath numbers (or object arrays of them).
Old spellings that stay for one release warn through :func:`deprecated`.

>>> import numpy as np
>>> python_value(np.float64(0.5)), python_value(np.array(2j)), python_value(np.ones(2)).shape
(0.5, 2j, (2,))
"""

from __future__ import annotations

import warnings

import numpy as np

__all__ = ["python_value", "deprecated", "concise_repr"]


def python_value(value):
    """A 0-d NumPy result as a Python ``float``/``complex``/``int``/``bool``; anything else unchanged."""
    if isinstance(value, np.ndarray):
        if value.ndim:
            return value
        value = value[()]
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if isinstance(value, np.complexfloating):
        return complex(value)
    return value


def deprecated(old, new, stacklevel=3):
    """Warn that ``old`` is deprecated in favour of ``new`` (kept for one release)."""
    warnings.warn(
        f"{old} is deprecated and will be removed in the next release; use {new}",
        DeprecationWarning,
        stacklevel=stacklevel,
    )


def _short(value, width=60):
    if isinstance(value, np.ndarray):
        return f"<array shape={value.shape} dtype={value.dtype}>"
    if isinstance(value, (list, tuple)) and len(value) > 6:
        return f"<{type(value).__name__} of {len(value)}>"
    if isinstance(value, dict) and len(value) > 6:
        return f"<dict of {len(value)}>"
    text = repr(value)
    return text if len(text) <= width else text[: width - 3] + "..."


def concise_repr(self):
    """A one-line repr of a result dataclass: arrays by shape, long values cut (as ``__repr__``)."""
    import dataclasses

    fields = [f for f in dataclasses.fields(self) if f.repr]
    inner = ", ".join(f"{f.name}={_short(getattr(self, f.name))}" for f in fields)
    return f"{type(self).__name__}({inner})"
