r"""The coarsest lattice that reaches an accuracy target, searched per residue class.

On integer lattices ``h/dx = N`` the lattice error of a kernel with interior knots
depends on ``N mod L`` (``L`` the knots' common denominator, the *residue modulus*):
each class has its own order and its own leading coefficient, and one class may reach a
target at ``N = 4`` while another needs ``N = 2000`` (the direct Laplacian with the cubic
spline, whose odd lattices carry a ``K^2``-growing term).  :func:`smallest_resolution`
therefore searches every class separately, extends the search until every class passes
over the second half of the range searched (where the lattice part is already in its
asymptotic ``phi^p`` regime, so it keeps passing), and never returns its search limit as
an answer: a target not reached below the limit is reported as such, and one that the
continuum error alone (``phi -> 0`` at this ``K``) exceeds is reported as unreachable,
which needs no limit at all.

>>> import numpy as np
>>> err = lambda N: 1.0 / N ** 2 + np.where(N % 2 == 1, 50.0 / N ** 2, 0.0)   # odd lattices worse
>>> r = smallest_resolution(err, 1e-3, modulus=2, floor=0.0)
>>> r.N, r.N_by_residue, r.reached
(226, {0: 32, 1: 227}, True)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Resolution", "smallest_resolution", "classes_note", "N_LIMIT"]

#: the largest ``h/dx`` searched (the validated range's ``1/phi_min`` is 1e5)
N_LIMIT = 100_000
#: at most this many sporadic passing lattices are listed
MAX_LISTED = 50


@dataclass(frozen=True)
class Resolution:
    """The answer of :func:`smallest_resolution` (plain data).

    Attributes
    ----------
    N : int or None
        The smallest ``h/dx`` from which the target holds on every finer integer lattice
        (``None``: not reached, see ``reason``).
    N_by_residue : dict
        ``{N mod L: N}``: the same, per residue class (``None`` where a class does not
        reach the target).
    also_passing : tuple
        Sporadic passes: coarser lattices that meet the target although a finer lattice of
        their own class does not (at most :data:`MAX_LISTED`).  A whole class that passes
        early is in ``N_by_residue`` instead (delta-SPH with the cubic spline at ``K = 100``:
        every even ``N`` from 2, every ``N`` from 6).
    searched_up_to : int
        The largest ``N`` evaluated.
    reached : bool
        Whether the target is met from ``N`` on.
    reason : str or None
        Why not: the continuum error alone exceeds the target (no lattice reaches it), or
        a class still fails at the search limit.
    """

    N: int | None
    N_by_residue: dict
    also_passing: tuple
    searched_up_to: int
    reached: bool
    reason: str | None

    def to_dict(self):
        return {
            "N": self.N,
            "N_by_residue": {str(r): n for r, n in self.N_by_residue.items()},
            "also_passing": list(self.also_passing),
            "searched_up_to": self.searched_up_to,
            "reached": self.reached,
            "reason": self.reason,
        }


def smallest_resolution(abs_error, target, modulus=1, floor=None, N_min=1, start=200, limit=N_LIMIT):
    """The smallest integer ``h/dx`` from which ``abs_error(N) <= target`` holds.

    Parameters
    ----------
    abs_error : callable
        ``|error|`` on an integer array of ``N`` (``inf`` where the wave is not resolvable).
    target : float
        The accuracy asked for.
    modulus : int
        The residue modulus ``L`` of the lattice error: the classes searched separately.
    floor : float or None
        ``|error|`` of the continuum limit at this wavelength (``phi -> 0``); above the
        target no lattice can reach it, and the search stops without a limit.
    N_min : int
        The coarsest lattice that resolves the wave.
    start, limit : int
        The first search range and the largest ``N`` searched.

    Returns
    -------
    Resolution
    """
    modulus = max(int(modulus), 1)
    N_min = max(int(N_min), 1)
    cap = max(int(start), N_min + 2 * modulus)
    errors = np.empty(0)
    Ns = np.empty(0, dtype=np.int64)
    while True:
        new = np.arange(Ns.size + 1, cap + 1, dtype=np.int64)
        values = np.full(new.shape, np.inf)
        ok = new >= N_min
        if ok.any():
            values[ok] = np.asarray(abs_error(new[ok]), dtype=float)
        Ns, errors = np.concatenate([Ns, new]), np.concatenate([errors, values])
        passing = errors <= target
        by_residue, lasts, settled = {}, {}, True
        for rho in range(modulus):
            cls = Ns % modulus == rho
            fails = Ns[cls & ~passing]
            last = lasts[rho] = int(fails[-1]) if fails.size else 0
            # settled: the class passes over the second half of the range (its lattice part is
            # in the asymptotic regime there and keeps falling); otherwise search further
            by_residue[rho] = int(Ns[cls & (Ns > last)][0]) if last < cap // 2 else None
            settled &= by_residue[rho] is not None
        if floor is not None and floor > target:
            return Resolution(
                None,
                {rho: None for rho in range(modulus)},
                tuple(int(n) for n in Ns[passing][:MAX_LISTED]),
                int(cap),
                False,
                f"the continuum error |B_0| = {floor:.3g} exceeds the target {target:.3g}: "
                "no lattice reaches it at this wavelength",
            )
        if settled or cap >= limit:
            break
        cap = min(limit, 4 * cap)
    if not settled:
        failing = [rho for rho, n in by_residue.items() if n is None]
        return Resolution(
            None,
            by_residue,
            tuple(int(n) for n in Ns[passing][:MAX_LISTED]),
            int(cap),
            False,
            f"N = {', '.join(str(r) for r in failing)} (mod {modulus}) still fails at N = {cap}, the search limit",
        )
    # every finer lattice passes once the last failing one of every class is behind
    N = max(max(lasts.values()) + 1, N_min)
    # sporadic passes below the answer that their class's own threshold does not explain
    starts = np.array([by_residue[int(n) % modulus] for n in Ns])
    also = tuple(int(n) for n in Ns[passing & (Ns < N) & (Ns < starts)][:MAX_LISTED])
    return Resolution(int(N), by_residue, also, int(cap), True, None)


def classes_note(N, N_by_residue, also_passing=()):
    """A short phrase for tables: the classes that pass below ``N`` (``"N = 0 mod 2 from
    2"``) and sporadic passes, or ``""``."""
    modulus = len(N_by_residue)
    parts = [
        f"N = {rho} mod {modulus} from {n}"
        for rho, n in sorted(N_by_residue.items())
        if n is not None and N is not None and n < N
    ]
    if also_passing:
        parts.append(
            "also N = " + ", ".join(str(n) for n in also_passing[:6]) + (", ..." if len(also_passing) > 6 else "")
        )
    return "; ".join(parts)
