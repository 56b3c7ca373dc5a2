"""Exact Bernoulli numbers and polynomials in rational arithmetic (``fractions``).

SymPy's ``bernoulli(n, x)`` builds a polynomial expression per call; the evaluator tables
need thousands of values ``B_n(x)`` at rational ``x``, which exact ``Fraction``
arithmetic gives in microseconds.  Convention: ``B_1 = -1/2`` (so ``B_n(0) = B_n``).

>>> numbers(4)
(Fraction(1, 1), Fraction(-1, 2), Fraction(1, 6), Fraction(0, 1), Fraction(-1, 30))
>>> polynomial(2, Fraction(1, 2))
Fraction(-1, 12)
"""

from __future__ import annotations

import functools
from fractions import Fraction
from math import comb

__all__ = ["numbers", "polynomial"]


_NUMBERS = [Fraction(1)]


def numbers(n):
    """``(B_0, ..., B_n)`` from ``sum_{k<m} C(m+1, k) B_k = -(m+1) B_m`` (extended as needed)."""
    while len(_NUMBERS) <= n:
        m = len(_NUMBERS)
        _NUMBERS.append(-sum(comb(m + 1, k) * _NUMBERS[k] for k in range(m)) / (m + 1))
    return tuple(_NUMBERS[: n + 1])


@functools.lru_cache(maxsize=65536)
def polynomial(n, x):
    """``B_n(x) = sum_k C(n, k) B_k x^(n-k)`` exactly (``x`` a ``Fraction`` or int)."""
    x = Fraction(x)
    numbers(n)
    B = _NUMBERS
    total, power = Fraction(0), Fraction(1)
    for k in range(n, -1, -1):  # Horner-free: powers of x built upwards
        total += comb(n, k) * B[k] * power
        power *= x
    return total
