"""The one validator: every public function and command checks its input here.

Each check either returns the value in canonical form (a Python ``float`` or ``int``,
a float64 array, an exact rational) or raises a :class:`~symsph.core.errors.SymsphError`
subclass with a one-line message that names the argument and the reason.  Nothing is
coerced silently: booleans, strings, complex numbers, masked arrays, ragged lists and
NaN are refused, not converted.

The validated range of the resolution ``(K, phi)`` is stated here once
(:data:`PHI_MIN`, :data:`K_MAX`); the float evaluators are tested over all of it.

>>> resolution(10.0, 0.1)
(array(10.), array(0.1))
>>> resolution(0.1, 0.1)
Traceback (most recent call last):
...
symsph.core.errors.DomainError: K = 0.1 is below the resolvable limit 2*phi = 0.2 (1 value(s)); the shortest lattice wave has K = 2 phi
>>> precision("50")
Traceback (most recent call last):
...
symsph.core.errors.DomainError: precision must be an integer number of digits, got '50' (str)
"""

from __future__ import annotations

import math
import numbers
import os

import numpy as np

from .errors import DomainError, ResourceError, UnknownNameError

__all__ = [
    "DomainError",
    "PHI_MIN",
    "K_MAX",
    "PRECISION_RANGE",
    "real",
    "integer",
    "real_array",
    "resolution",
    "spacing",
    "wavelength",
    "precision",
    "choice",
    "memory_budget",
    "check_memory",
    "time_budget",
    "check_time",
    "worker_count",
]

#: Smallest spacing ``phi = dx/h`` the evaluators accept (100 000 neighbours per support radius).
PHI_MIN = 1e-5
#: Largest wavelength ``K = lambda/h`` the evaluators accept.
K_MAX = 1e10
#: Digits accepted by ``precision=`` (the mpmath reference).
PRECISION_RANGE = (10, 1000)

_EPS = float(np.finfo(float).eps)


def _describe(value):
    text = repr(value)
    if len(text) > 40:
        text = text[:37] + "..."
    return f"{text} ({type(value).__name__})"


def real(value, name, *, lo=None, hi=None, lo_open=False, hi_open=False):
    """A finite real scalar as ``float`` within ``[lo, hi]`` (open ends on request)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise DomainError(f"{name} must be a real number, got {_describe(value)}")
    v = float(value)
    if not math.isfinite(v):
        raise DomainError(f"{name} must be finite, got {v!r}")
    if lo is not None and (v < lo or (lo_open and v == lo)):
        raise DomainError(f"{name} must be {'>' if lo_open else '>='} {lo!r}, got {v!r}")
    if hi is not None and (v > hi or (hi_open and v == hi)):
        raise DomainError(f"{name} must be {'<' if hi_open else '<='} {hi!r}, got {v!r}")
    return v


def integer(value, name, *, lo=None, hi=None):
    """An ``int`` within ``[lo, hi]``; floats with integral value are refused (ambiguous)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise DomainError(f"{name} must be an integer, got {_describe(value)}")
    v = int(value)
    if lo is not None and v < lo:
        raise DomainError(f"{name} must be at least {lo}, got {v}")
    if hi is not None and v > hi:
        raise DomainError(f"{name} must be at most {hi}, got {v}")
    return v


def real_array(value, name):
    """``value`` as a float64 array (any shape); refuses what would convert silently."""
    if isinstance(value, np.ma.MaskedArray):
        raise DomainError(f"{name}: masked arrays are not supported (fill or compress them first)")
    if isinstance(value, (str, bytes)):
        raise DomainError(f"{name} must be a real number or an array of them, got {_describe(value)}")
    try:
        arr = np.asarray(value)
    except ValueError:
        raise DomainError(
            f"{name} must be a real number or a rectangular array of them (got a ragged sequence)"
        ) from None
    if arr.dtype == object:
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise DomainError(
                f"{name} must be a real number or a rectangular array of them, got {_describe(value)}"
            ) from None
    if arr.dtype.kind == "b":
        raise DomainError(f"{name} must be real numbers, got booleans")
    if arr.dtype.kind == "c":
        raise DomainError(f"{name} must be real numbers, got complex values")
    if arr.dtype.kind not in "iuf":
        raise DomainError(f"{name} must be real numbers, got an array of {arr.dtype}")
    arr = arr.astype(np.float64, copy=False)
    bad = ~np.isfinite(arr)
    if bad.any():
        raise DomainError(f"{name} must be finite; got {float(arr[bad].flat[0])} ({int(bad.sum())} value(s))")
    return arr


def spacing(phi, name="phi", *, phi_min=PHI_MIN):
    """``phi = dx/h`` as a float64 array in ``[phi_min, 1]``."""
    if type(phi) is float and phi_min <= phi <= 1:  # the common scalar call, without the array checks
        return np.asarray(phi)
    ph = real_array(phi, name)
    bad = (ph <= 0) | (ph > 1)
    if bad.any():
        raise DomainError(
            f"{name} = dx/h must lie in (0, 1]; got {name} = {float(ph[bad].flat[0])!r} ({int(bad.sum())} value(s))"
        )
    bad = ph < phi_min
    if bad.any():
        raise DomainError(
            f"{name} = {float(ph[bad].flat[0])!r} is below the validated range {name} >= {phi_min:g} "
            f"({int(bad.sum())} value(s))"
        )
    return ph


def wavelength(K, name="K"):
    """``K = lambda/h`` as a float64 array in ``(0, K_MAX]`` (no lattice involved)."""
    Kv = real_array(K, name)
    bad = Kv <= 0
    if bad.any():
        raise DomainError(f"{name} = lambda/h must be positive; got {float(Kv[bad].flat[0])!r}")
    bad = Kv > K_MAX
    if bad.any():
        raise DomainError(
            f"{name} = {float(Kv[bad].flat[0])!r} is above the validated range {name} <= {K_MAX:g} "
            f"({int(bad.sum())} value(s))"
        )
    return Kv


def resolution(K, phi, nyquist=None):
    """Broadcast ``(K, phi)`` to float64 arrays inside the validated, resolvable domain:
    ``PHI_MIN <= phi <= 1`` and ``2 phi <= K <= K_MAX`` (``K = 2 phi`` is the Nyquist wave).

    On a 2D or 3D lattice the shortest wave depends on the direction: ``nyquist`` (an
    array broadcasting with ``K``) replaces the factor 2 by ``K_min/phi`` of each wave."""
    Kv = real_array(K, "K")
    ph = real_array(phi, "phi")
    try:
        Kv, ph = np.broadcast_arrays(Kv, ph)
        if nyquist is not None:
            Kv, ph, factor = np.broadcast_arrays(Kv, ph, np.asarray(nyquist, dtype=float))
    except ValueError:
        raise DomainError(f"K and phi cannot be broadcast together (shapes {Kv.shape} and {ph.shape})") from None
    ph = spacing(ph)
    Kv = wavelength(Kv)
    if nyquist is not None:
        bad = Kv < factor * ph * (1 - 4 * _EPS)
        if bad.any():
            i = np.flatnonzero(bad.ravel())[0]
            raise DomainError(
                f"K = {float(Kv.flat[i])!r} is below the resolvable limit {float(factor.flat[i]):.6g}*phi = "
                f"{float(factor.flat[i] * ph.flat[i])!r} in this direction ({int(bad.sum())} value(s)); the "
                "shortest lattice wave reaches the Brillouin zone's edge (K = 2 phi along a square or cubic axis)"
            )
        return Kv, ph
    bad = Kv < 2 * ph * (1 - 4 * _EPS)
    if bad.any():
        i = np.flatnonzero(bad.ravel())[0]
        raise DomainError(
            f"K = {float(Kv.flat[i])!r} is below the resolvable limit 2*phi = {2 * float(ph.flat[i])!r} "
            f"({int(bad.sum())} value(s)); the shortest lattice wave has K = 2 phi"
        )
    return Kv, ph


def precision(digits):
    """Digits for the mpmath reference: an integer in :data:`PRECISION_RANGE`."""
    if isinstance(digits, (bool, np.bool_)) or not isinstance(digits, numbers.Integral):
        raise DomainError(f"precision must be an integer number of digits, got {_describe(digits)}")
    lo, hi = PRECISION_RANGE
    if not lo <= int(digits) <= hi:
        raise DomainError(f"precision must be between {lo} and {hi} digits, got {int(digits)}")
    return int(digits)


def choice(value, kind, valid):
    """``value`` if it is one of ``valid`` (strings), else :class:`UnknownNameError`."""
    if not isinstance(value, str) or value not in valid:
        raise UnknownNameError(kind, value, valid)
    return value


#: the conventions for a neighbour exactly on the support's edge ``q = 1`` (integer ``1/phi``):
#: ``"exclude"``, the half-open support ``q < 1`` (the default); ``"include"``, it interacts
#: with the kernel's inside limits ``w(1-), w'(1-), w''(1-)``.  They differ only for kernels
#: that do not vanish at the edge (the truncated Gaussians).
EDGES = ("exclude", "include")


def edge(value):
    """``value`` if it is one of :data:`EDGES`."""
    return choice(value, "edge convention", EDGES)


# ---- resources ---------------------------------------------------------------------------
def _env_number(name, default):
    text = os.environ.get(name)
    if not text:
        return default
    try:
        value = float(text)
    except ValueError:
        raise DomainError(f"${name} must be a number, got {text!r}") from None
    if not value > 0:
        raise DomainError(f"${name} must be positive, got {text!r}")
    return value


def _physical_memory():
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 8 * 2**30


def memory_budget():
    """Bytes one computation may allocate: ``$SYMSPH_MEMORY_BUDGET`` (bytes), else half the
    machine's memory."""
    return _env_number("SYMSPH_MEMORY_BUDGET", _physical_memory() / 2)


def check_memory(estimate_bytes, what, hint=""):
    """Refuse work whose estimated memory exceeds :func:`memory_budget` (before it starts)."""
    budget = memory_budget()
    if estimate_bytes > budget:
        raise ResourceError(
            f"{what} needs about {_bytes(estimate_bytes)}, above the memory budget of "
            f"{_bytes(budget)} ($SYMSPH_MEMORY_BUDGET)" + (f"; {hint}" if hint else "")
        )


def time_budget():
    """Seconds one computation may be expected to run: ``$SYMSPH_TIME_BUDGET`` (default 3600)."""
    return _env_number("SYMSPH_TIME_BUDGET", 3600.0)


def check_time(estimate_seconds, what, hint=""):
    """Refuse work whose estimated run time exceeds :func:`time_budget` (before it starts)."""
    budget = time_budget()
    if estimate_seconds > budget:
        raise ResourceError(
            f"{what} would take about {estimate_seconds:.3g} s, above the time budget of "
            f"{budget:.3g} s ($SYMSPH_TIME_BUDGET)" + (f"; {hint}" if hint else "")
        )


def _bytes(n):
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if n < 1024 or unit == "TB":
            return f"{n:.3g} {unit}"
        n /= 1024
    return f"{n:.3g} TB"


def worker_count(requested, blocks):
    """Worker processes for ``blocks`` independent jobs: at most the blocks and the cores."""
    requested = integer(requested, "jobs", lo=1)
    cores = os.cpu_count() or 1
    return max(1, min(requested, int(blocks), cores))
