"""An independent 50-digit linearisation of the nonlinear compressible SPH equations.

Written from the equations as the issue states them (no symsph derivation code, no
declared systems): plain loops over a periodic lattice, kernel values from the kernel's
piecewise definition only.  The Jacobian of the right-hand side is taken by central
differences at high precision (step 1e-45 at 110 digits), applied to
the Fourier mode ``exp(i k x_a)`` in each field; on a periodic box holding whole
wavelengths the result at particle 0 is the symbol ``A(k)`` of the infinite lattice
exactly (the kernel has compact support), and ``Omega = i s / k`` over the
eigenvalues ``s`` of ``A``.
"""

from fractions import Fraction

import mpmath
import sympy as sp

from symsph.core.symbols import q

DPS = 110
#: the truncation error is O(STEP^2) where the right-hand side is smooth, but O(STEP) times
#: the jump where a neighbour sits on a breakpoint at which the kernel's second derivative
#: jumps (C^2 kernels at q = 1 on integer 1/phi): 1e-45 keeps both below 1e-44
STEP = mpmath.mpf(10) ** -45


class Kernel:
    """``W^(n)(x)`` (even extension, support 1) at mpmath precision from the pieces."""

    def __init__(self, kern):
        self.pieces = {
            n: [
                (
                    mpmath.mpf(sp.Rational(a).p) / sp.Rational(a).q,
                    mpmath.mpf(sp.Rational(b).p) / sp.Rational(b).q,
                    sp.lambdify(q, e, "mpmath"),
                )
                for a, b, e in kern.derivative_pieces(n)
            ]
            for n in (0, 1, 2)
        }

    def __call__(self, x, n=0):
        s = abs(x)
        for a, b, f in self.pieces[n]:
            if a <= s < b:
                value = mpmath.mpf(f(s))
                return -value if (n % 2 and x < 0) else value
        return mpmath.mpf(0)


class Lattice:
    """A periodic lattice of ``n`` particles with spacing ``dx`` (box ``n dx``)."""

    def __init__(self, phi, n):
        self.dx = mpmath.mpf(Fraction(phi).numerator) / Fraction(phi).denominator
        self.n = n
        self.box = self.dx * n

    def pairs(self, x, a):
        """``(b, x_ab)`` for every neighbour image within the support of particle ``a``."""
        out = []
        reach = int(mpmath.ceil(1 / self.box)) + 1
        for b in range(self.n):
            for shift in range(-reach, reach + 1):
                r = x[a] - x[b] - shift * self.box
                if abs(r) < 1 and not (b == a and shift == 0):
                    out.append((b, r))
        return out


def rhs(state, lat, W, f):
    """``(dx/dt, dv/dt, drho/dt)`` at particle 0 of the nonlinear equations for the
    formulation ``f`` (a dict with the keywords of ``sound.wave``)."""
    xi, v, rho_state = state
    dx, n = lat.dx, lat.n
    m = dx
    x = [a * dx + xi[a] for a in range(n)]
    pairs = {a: lat.pairs(x, a) for a in range(n)}
    if f["density"] == "summation":
        rho = [m * W(0) + sum(m * W(r) for _, r in pairs[a]) for a in range(n)]
    else:
        rho = list(rho_state)
    R = f["rho_bg"]
    beta = f["background"]
    P = [beta * R + (rho[a] - R) for a in range(n)]  # c = 1
    a = 0
    acc = mpmath.mpf(0)
    for b, r in pairs[a]:
        dW = W(r, 1)
        if f["pressure"] == "symmetric":
            acc -= m * (P[a] / rho[a] ** 2 + P[b] / rho[b] ** 2) * dW
        else:
            acc -= m * (P[b] - P[a]) / (rho[a] * rho[b]) * dW
    visc = f.get("viscosity")
    if visc == "monaghan" and f.get("switch", "averaged") != "off":
        raise ValueError("the reference linearises the unswitched artificial viscosity only (switch='off')")
    if visc == "monaghan":
        hs = f["hs"]
        for b, r in pairs[a]:
            mu = hs * (v[a] - v[b]) * r / (r * r + f["eps"] * hs * hs)
            Pi = -f["alpha"] * mu / ((rho[a] + rho[b]) / 2)
            acc -= m * Pi * W(r, 1)
    elif visc is not None:
        acc += f["nu"] * laplacian(visc, v, rho, pairs, m, W, a)
    drho = mpmath.mpf(0)
    if f["density"] == "continuity":
        for b, r in pairs[a]:
            drho += m * (v[a] - v[b]) * W(r, 1)
        if f.get("diffusion", 0) and f.get("delta_sph", "molteni") == "antuono":
            # Antuono et al.: psi_ab = -2 (rho_b - rho_a) x_ab/x_ab^2 - (g_a + g_b), g the
            # density gradient renormalised by 1/sum_b (x_b - x_a) W'_ab V_b
            def grad(c):
                L = 1 / sum(-r * W(r, 1) * m / rho[b] for b, r in pairs[c])
                return L * sum((rho[b] - rho[c]) * W(r, 1) * m / rho[b] for b, r in pairs[c])

            gs = {c: grad(c) for c in {b for b, _ in pairs[a]} | {a}}
            drho += f["diffusion"] * sum(
                (-2 * (rho[b] - rho[a]) / r - (gs[a] + gs[b])) * W(r, 1) * m / rho[b] for b, r in pairs[a]
            )
        elif f.get("diffusion", 0):
            drho += f["diffusion"] * laplacian("brookshaw", rho, rho, pairs, m, W, a)
    return v[a], acc, drho


def laplacian(scheme, u, rho, pairs, m, W, a):
    """The seed's four SPH Laplacians with the particle volume ``m / rho_b``."""

    def vol(b):
        return m / rho[b]

    if scheme == "direct":
        return vol(a) * u[a] * W(0, 2) + sum(vol(b) * u[b] * W(r, 2) for b, r in pairs[a])
    if scheme == "difference":
        return sum(vol(b) * (u[b] - u[a]) * W(r, 2) for b, r in pairs[a])
    if scheme == "brookshaw":
        return sum(2 * vol(b) * (u[a] - u[b]) * W(r, 1) / r for b, r in pairs[a])
    if scheme == "nested":

        def g(c):
            return sum(vol(b) * (u[b] - u[c]) * W(r, 1) for b, r in pairs[c])

        needed = {b for b, _ in pairs[a]} | {a}
        gs = {c: g(c) for c in needed}
        return sum(vol(b) * (gs[b] - gs[a]) * W(r, 1) for b, r in pairs[a])
    raise ValueError(scheme)


def symbol_matrix(kern, formulation, K, phi, n_particles):
    """``A(k)`` at particle 0 by central differences of the nonlinear right-hand side."""
    with mpmath.workdps(DPS):
        W = Kernel(kern)
        lat = Lattice(phi, n_particles)
        f = dict(formulation)
        f.setdefault("hs", mpmath.mpf(1) / 2)
        f.setdefault("eps", mpmath.mpf(1) / 100)
        f.setdefault("alpha", 1)
        f.setdefault("background", 0)
        for key in ("hs", "eps", "nu", "alpha", "background", "diffusion"):
            if key in f:
                f[key] = (
                    mpmath.mpf(Fraction(repr(f[key])).numerator) / Fraction(repr(f[key])).denominator
                    if not isinstance(f[key], mpmath.mpf)
                    else f[key]
                )
        n = lat.n
        zero = [mpmath.mpf(0)] * n
        if f["density"] == "summation":
            f["rho_bg"] = lat.dx * W(0) + sum(lat.dx * W(r) for _, r in lat.pairs([a * lat.dx for a in range(n)], 0))
            fields = ("x", "v")
        else:
            f["rho_bg"] = mpmath.mpf(1)
            fields = ("x", "v", "rho")
        base = [list(zero), list(zero), [f["rho_bg"]] * n]
        k = 2 * mpmath.pi / mpmath.mpf(Fraction(K).numerator) * Fraction(K).denominator
        A = mpmath.matrix(len(fields), len(fields))
        for col, name in enumerate(fields):
            for part, wave in ((1, mpmath.cos), (1j, mpmath.sin)):
                mode = [wave(k * a * lat.dx) for a in range(n)]
                plus = [list(s) for s in base]
                minus = [list(s) for s in base]
                for a in range(n):
                    plus[col][a] += STEP * mode[a]
                    minus[col][a] -= STEP * mode[a]
                rp, rm = rhs(plus, lat, W, f), rhs(minus, lat, W, f)
                for row in range(len(fields)):
                    A[row, col] += part * (rp[row] - rm[row]) / (2 * STEP)
        return A, k


def modes(kern, formulation, K, phi, n_particles):
    """Every ``Omega = omega/(c k)`` of the linearised nonlinear equations (mpmath).

    Kernels that jump at the support edge (the truncated Gaussians) make the summation
    density's derivative a delta function when a neighbour sits exactly at ``q = 1``
    (integer ``1/phi``): there the linearisation does not exist; use other lattices."""
    A, k = symbol_matrix(kern, formulation, K, phi, n_particles)
    with mpmath.workdps(DPS):
        s = mpmath.eig(A, left=False, right=False)
        return sorted((1j * si / k for si in s), key=lambda z: -z.real)
