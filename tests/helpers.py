"""Independent reference computations for the tests (no symsph derivation code)."""

import mpmath
import numpy as np
import sympy as sp

from symsph.core.symbols import K as Ksym, q


def brute_force_multiplier(scheme_name, kern, phi, periods=1, wavelength_cells=None, n_particles=None):
    """Apply an SPH Laplacian to exp(i k x) on a periodic uniform lattice by pairwise sums.

    Uses only ``kern.value`` (kernel values and derivatives).  Returns (K, M) with
    M = -L[u](x_0) / (k^2 u(x_0)).  Support radius h = 1, spacing dx = phi.
    """
    dx = phi
    n = n_particles
    box = n * dx
    k = 2 * np.pi * periods / box
    x = np.arange(n) * dx
    u = np.exp(1j * k * x)

    def pair_sums(field, derivative, weight):
        out = np.zeros(n, dtype=complex)
        for a in range(n):
            r = x[a] - x
            r = r - box * np.round(r / box)  # minimum image, x_ab = x_a - x_b
            mask = np.abs(r) < 1.0
            rr = r[mask]
            w = kern.value(rr, derivative)  # W^(n)(x_ab) with h = 1
            out[a] = weight(field[a], field[mask], rr, w)
        return out

    if scheme_name == "direct":
        L = pair_sums(u, 2, lambda ua, ub, r, w: np.sum(dx * ub * w))
    elif scheme_name == "difference":
        L = pair_sums(u, 2, lambda ua, ub, r, w: np.sum(dx * (ub - ua) * w))
    elif scheme_name == "brookshaw":

        def f(ua, ub, r, w):
            nz = r != 0
            return np.sum(2 * dx * (ua - ub[nz]) * w[nz] / r[nz])

        L = pair_sums(u, 1, f)
    elif scheme_name == "nested":
        g = pair_sums(u, 1, lambda ua, ub, r, w: np.sum(dx * (ub - ua) * w))
        L = pair_sums(g, 1, lambda ga, gb, r, w: np.sum(dx * (gb - ga) * w))
    else:
        raise ValueError(scheme_name)
    M = -L[0] / (k**2 * u[0])
    K = (box / periods) / 1.0
    return K, M


def continuum_mp(cm, K_value, dps=50):
    """M_0(K) from mpmath quadrature of the derived integrands (no closed form)."""
    from symsph.core.symbols import phi

    with mpmath.workdps(dps):
        Kv = mpmath.mpf(K_value)
        vals = []
        for s in cm.sums:
            tot = mpmath.mpf(0)
            for a, b, expr in s.integrand_pieces():
                f = sp.lambdify(q, expr.subs(Ksym, Kv), "mpmath")
                tot += mpmath.quad(f, [mpmath.mpf(a.p) / a.q, mpmath.mpf(b.p) / b.q])
            vals.append(tot)
        E = sp.lambdify([Ksym, phi] + list(cm.symbols), cm.combination, "mpmath")
        return E(Kv, 0, *vals)


def lattice_mp(cm, K_value, phi_value, dps=50):
    """M(K, phi) by direct mpmath summation of the derived integrands; phi exact (mpf/rational)."""
    from symsph.core.symbols import phi

    with mpmath.workdps(dps):
        Kv = mpmath.mpf(K_value)
        if isinstance(phi_value, (sp.Rational, int)):  # exact rationals converted here,
            phi_value = sp.Rational(phi_value)  # at the working precision
            ph = mpmath.mpf(phi_value.p) / phi_value.q
        else:
            ph = phi_value
        N = int(mpmath.floor(1 / ph + mpmath.mpf(10) ** (-dps + 5)))
        vals = []
        for s in cm.sums:
            pieces = [
                (mpmath.mpf(a.p) / a.q, mpmath.mpf(b.p) / b.q, sp.lambdify(q, expr.subs(Ksym, Kv), "mpmath"))
                for a, b, expr in s.integrand_pieces()
            ]
            tot = mpmath.mpf(0)
            eps = mpmath.mpf(10) ** (-dps + 8)
            for jj in range(1, N + 1):
                xq = jj * ph
                for a, b, f in pieces:
                    if a - eps <= xq < b - eps:
                        tot += f(xq)
                        break
            vals.append(ph * tot)
        E = sp.lambdify([Ksym, phi] + list(cm.symbols), cm.combination, "mpmath")
        return E(Kv, ph, *vals)


def loglog_slope(xs, ys):
    """Least-squares slope of log|y| against log x."""
    lx = np.log([float(v) for v in xs])
    ly = np.log([abs(float(v)) for v in ys])
    return float(np.polyfit(lx, ly, 1)[0])


#: a small scene with two schemes, two kernels and two outputs: the parallel and distributed
#: runs compare their files with a serial run of it
PARALLEL_SCENE = """
[select]
schemes = ["difference", "brookshaw"]
kernels = ["wendland_c2", "cubic_spline"]
[[output]]
kind = "cheapest"
K = [10.0, 50.0]
target = 1e-3
N_max = 100
file = "cheap.json"
[[output]]
kind = "error_map"
K = {min = 1.0, max = 100.0, points = 12}
phi = {min = 0.05, max = 0.5, points = 8}
file = "map.json"
"""
