"""Fast exact integrals in ``q`` of the integrands that the derivation produces.

SymPy's general ``integrate`` spends minutes in ``heurisch`` on
``q^n exp(-c q^2)``; these integrands are always sums of
``poly(q) * exp(-c q^2)`` (Gaussian kernels) or polynomials, which have exact
closed forms: ``int q^n e^{-c q^2} = -q^{n-1} e^{-c q^2}/(2c) + (n-1)/(2c) int q^{n-2} e^{-c q^2}``.
Anything else falls back to ``sympy.integrate``.
"""

import functools

import sympy as sp

from ..core.symbols import q

__all__ = ["integrate_q", "derivatives_at", "taylor_at_zero"]


def _gaussian_moment(n, c, a, b):
    """``int_a^b q^n exp(-c q^2) dq`` exactly."""
    if n == 0:
        r = sp.sqrt(c)
        return sp.sqrt(sp.pi) / (2 * r) * (sp.erf(r * b) - sp.erf(r * a))
    if n == 1:
        return (sp.exp(-c * a**2) - sp.exp(-c * b**2)) / (2 * c)
    boundary = (a ** (n - 1) * sp.exp(-c * a**2) - b ** (n - 1) * sp.exp(-c * b**2)) / (2 * c)
    return boundary + sp.Rational(n - 1) / (2 * c) * _gaussian_moment(n - 2, c, a, b)


def _split_gaussian(term):
    """``(coefficient, n, c)`` if ``term = coefficient * q**n * exp(-c q**2)``, else ``None``."""
    coeff, n, c = sp.Integer(1), 0, sp.Integer(0)
    for f in sp.Mul.make_args(term):
        if not f.has(q):
            coeff *= f
        elif isinstance(f, sp.exp):
            poly = sp.Poly(sp.expand(f.args[0]), q) if f.args[0].is_polynomial(q) else None
            if poly is None or poly.degree() != 2 or poly.coeff_monomial(q) != 0:
                return None
            c += -poly.coeff_monomial(q**2)
            coeff *= sp.exp(poly.coeff_monomial(1))
        else:
            base, e = f.as_base_exp()
            if base == q and e.is_Integer and e >= 0:
                n += int(e)
            else:
                return None
    return coeff, n, c


def _mask_constants(expr):
    """Replace q-free, non-rational subexpressions by dummies.

    Expanding ``exp(-9 q^2) / (exp(-9) + c)`` makes SymPy fold the exponential
    into the denominator; with the constant masked the expansion stays a sum of
    ``c q^n exp(-9 q^2)``.
    """
    mapping = {}

    def visit(e):
        if not e.has(q):
            return e if e.is_Rational else mapping.setdefault(e, sp.Dummy())
        if e.is_Atom:
            return e
        return e.func(*[visit(arg) for arg in e.args])

    masked = visit(expr)
    return masked, {d: e for e, d in mapping.items()}


@functools.lru_cache(maxsize=4096)
def integrate_q(expr, a, b, fast_only=False):
    """``int_a^b expr dq`` (exact); with ``fast_only`` return ``None`` rather than
    fall back to ``sympy.integrate``."""
    masked, constants = _mask_constants(sp.sympify(expr))
    expr = sp.expand(masked)
    if expr.is_polynomial(q):
        anti = sp.Poly(expr, q).integrate().as_expr()
        return (anti.subs(q, b) - anti.subs(q, a)).xreplace(constants)
    total = 0
    for term in sp.Add.make_args(expr):
        if not term.has(q):
            total += term * (b - a)
            continue
        split = _split_gaussian(term)
        if split is not None and split[2] != 0:
            coeff, n, c = split
            total += coeff * _gaussian_moment(n, c, a, b)
        elif split is not None:
            coeff, n, _ = split
            total += coeff * (b ** (n + 1) - a ** (n + 1)) / (n + 1)
        elif fast_only:
            return None
        else:
            total += sp.integrate(term.xreplace(constants), (q, a, b))
    return total.xreplace(constants)


def integral_or_number(expr, a, b, dps=60, exact=True):
    """``int_a^b expr dq``: exact where :func:`integrate_q` finds it without SymPy's general
    search, or (``exact``) by that search for an integrand without a ``q``-dependent
    exponential (a regularised term with a polynomial kernel: atan and log); otherwise a
    ``dps``-digit ``Float`` by mpmath quadrature (a regularised term times a Gaussian has
    no closed form, and the search would take minutes and fail)."""
    value = integrate_q(expr, a, b, fast_only=True)
    if value is not None:
        return value
    expr = sp.sympify(expr)
    if exact and not any(e.has(q) for e in expr.atoms(sp.exp)):
        return integrate_q(expr, a, b)
    import mpmath

    f = sp.lambdify(q, expr, "mpmath")
    a, b = sp.Rational(a), sp.Rational(b)
    with mpmath.workdps(dps + 10):
        value = mpmath.quad(f, [mpmath.mpf(a.p) / a.q, mpmath.mpf(b.p) / b.q])
    return sp.Float(value, dps)


def _exp_polynomial_form(expr):
    """``{g: P}`` with ``expr = sum P(q) exp(g(q))`` (``g`` polynomial), or ``None``."""
    masked, constants = _mask_constants(sp.sympify(expr))
    parts = {}
    for term in sp.Add.make_args(sp.expand(masked)):
        g, rest = sp.Integer(0), sp.Integer(1)
        for f in sp.Mul.make_args(term):
            if isinstance(f, sp.exp) and f.has(q):
                if not f.args[0].is_polynomial(q):
                    return None
                g += f.args[0]
            else:
                rest *= f
        if not rest.is_polynomial(q):
            return None
        parts[g] = parts.get(g, 0) + rest
    return {g: (sp.Poly(P, q), constants) for g, P in parts.items()}


def taylor_at_zero(expr, order):
    """``[c_0, ..., c_(order-1)]``: the Taylor coefficients in ``q`` at 0 of a sum of
    ``P(q) exp(g(q))`` (``P``, ``g`` polynomial), exactly.  The exponentials become their
    Taylor polynomials with the ``q``-free constants masked: ``sympy.series`` of the
    Gaussian kernels' ``erf``-laden constants takes minutes."""
    masked, constants = _mask_constants(sp.sympify(expr))
    masked = masked.replace(
        lambda e: isinstance(e, sp.exp) and e.has(q),
        lambda e: sum(e.args[0] ** m / sp.factorial(m) for m in range(order)),
    )
    poly = sp.Poly(sp.expand(masked), q)
    return [poly.coeff_monomial(q**n).xreplace(constants) for n in range(order)]


def derivatives_at(expr, point, m_max):
    """``[d^m expr/dq^m at point for m = 0..m_max]`` exactly.

    Sums of ``P(q) exp(g(q))`` use ``(P e^g)' = (P' + g' P) e^g`` on polynomials
    (fast and exact); anything else falls back to repeated differentiation.
    """
    form = _exp_polynomial_form(expr)
    if form is not None:
        values = [0] * (m_max + 1)
        for g, (P, constants) in form.items():
            gp = sp.Poly(sp.diff(g, q), q)
            eg = sp.exp(g.subs(q, point)) if g != 0 else 1
            for m in range(m_max + 1):
                values[m] += (P.as_expr().subs(q, point) * eg).xreplace(constants)
                P = P.diff(q) + gp * P
        return [sp.expand(v) for v in values]
    rational = _rational_taylor(expr, point, m_max)
    if rational is not None:
        return rational
    mixed = _exp_rational_derivatives(expr, point, m_max)
    if mixed is not None:
        return mixed
    values, d = [], expr
    for m in range(m_max + 1):
        values.append(d.subs(q, point))
        d = sp.diff(d, q)
    return values


def _exp_rational_derivatives(expr, point, m_max):
    """Derivatives of ``sum R(q) exp(g(q))`` (``R`` rational, ``g`` polynomial: a
    regularised term times a Gaussian) by Leibniz's rule on the two factors' exact
    derivatives; repeated differentiation of the product swells for minutes."""
    masked, constants = _mask_constants(sp.sympify(expr))
    parts = {}
    for term in sp.Add.make_args(masked):
        g, rest = sp.Integer(0), sp.Integer(1)
        # numerator and denominator apart, exponentials factored out of each (expand would
        # push exp(-g) into a denominator's sum)
        num, den = sp.fraction(sp.together(term))
        for part, sign in ((num, 1), (den, -1)):
            for f in sp.Mul.make_args(sp.factor_terms(part)):
                # exp(x).as_base_exp() is (E, x): a power of an exponential is read by hand
                base, power = (f.base, f.exp) if isinstance(f, sp.Pow) else (f, sp.Integer(1))
                if isinstance(base, sp.exp) and base.has(q):
                    if not base.args[0].is_polynomial(q) or not power.is_Integer:
                        return None
                    g += sign * power * base.args[0]
                else:
                    rest *= f**sign
        g = sp.expand(g)
        parts[g] = parts.get(g, 0) + rest
    values = [sp.Integer(0)] * (m_max + 1)
    for g, R in parts.items():
        r_der = _rational_taylor(R, point, m_max)
        if r_der is None:
            return None
        # (P e^g)' = (P' + g' P) e^g from P = 1: the derivatives of e^g at the point
        gp = sp.Poly(sp.diff(g, q), q)
        eg = sp.exp(g.subs(q, point)) if g != 0 else 1
        P, e_der = sp.Poly(1, q), []
        for m in range(m_max + 1):
            e_der.append(P.as_expr().subs(q, point) * eg)
            P = P.diff(q) + gp * P
        for m in range(m_max + 1):
            values[m] += sum(sp.binomial(m, j) * r_der[j] * e_der[m - j] for j in range(m + 1))
    return [sp.expand(v.xreplace(constants)) for v in values]


def _rational_taylor(expr, point, m_max):
    """Derivatives of a rational function at ``point`` from its Taylor recurrence.

    With ``r = P/D`` and ``t = q - point``, the series ``S`` solves ``D S = P`` order by
    order: ``S_k = (p_k - sum_{i>=1} d_i S_{k-i}) / d_0`` (exact, no expression swell).
    """
    masked, constants = _mask_constants(sp.sympify(expr))
    num, den = sp.fraction(sp.cancel(sp.together(masked)))
    if not (num.is_polynomial(q) and den.is_polynomial(q)):
        return None
    t = sp.Dummy("t")
    p = sp.Poly(sp.expand(num.subs(q, point + t)), t).all_coeffs()[::-1]
    d = sp.Poly(sp.expand(den.subs(q, point + t)), t).all_coeffs()[::-1]
    if d[0] == 0:
        return None  # a pole at the point: let the caller take limits
    series = []
    for k in range(m_max + 1):
        acc = p[k] if k < len(p) else 0
        for i in range(1, min(k, len(d) - 1) + 1):
            acc -= d[i] * series[k - i]
        series.append(sp.expand(acc / d[0]))
    return [(sp.factorial(k) * s).xreplace(constants) for k, s in enumerate(series)]


def numeric_moments(expr, a, b, p_max, dps):
    """``[int_a^b q^p expr dq for p = 0..p_max]`` as mpmath numbers at ``dps`` digits.

    Polynomials: exact rational moments, rounded once.  ``P(q) exp(-c q^2 + d)``: the
    recursion ``G_n = (a^(n-1) e^(-c a^2) - b^(n-1) e^(-c b^2))/(2c) + (n-1)/(2c) G_(n-2)``,
    run with enough guard digits for its growth.  Anything else: mpmath quadrature.
    """
    import mpmath

    expr = sp.sympify(expr)
    a, b = sp.Rational(a), sp.Rational(b)
    with mpmath.workdps(dps + 10):
        A, Bv = mpmath.mpf(a.p) / a.q, mpmath.mpf(b.p) / b.q
        if expr.is_polynomial(q):
            coeffs = sp.Poly(sp.expand(expr), q).all_coeffs()[::-1]
            out = []
            for p in range(p_max + 1):
                total = sp.Integer(0)
                for i, c in enumerate(coeffs):
                    if c != 0:
                        n = p + i + 1
                        total += c * (b**n - a**n) / n
                out.append(mpmath.mpf(total.p) / total.q if total.is_Rational else mpmath.mpf(sp.N(total, dps + 10)))
            return out
        form = _exp_polynomial_form(expr)
        if form is not None and all(sp.Poly(g, q).degree() <= 2 and sp.Poly(g, q).coeff_monomial(q) == 0 for g in form):
            guard = int(p_max * 0.6) + 20  # the forward recursion loses ~log10(n!/(2c)^(n/2)) digits
            with mpmath.workdps(dps + 10 + guard):
                out = [mpmath.mpf(0)] * (p_max + 1)
                for g, (P, constants) in form.items():
                    poly = sp.Poly(g, q)
                    c = -poly.coeff_monomial(q**2)
                    shift = mpmath.exp(mpmath.mpf(sp.N(poly.coeff_monomial(1).xreplace(constants), dps + guard + 20)))
                    Pc = [mpmath.mpf(sp.N(v.xreplace(constants), dps + guard + 20)) for v in P.all_coeffs()[::-1]]
                    top = p_max + len(Pc)
                    G = [mpmath.mpf(0)] * (top + 1)
                    A2, B2 = A, Bv
                    if c == 0:
                        for n in range(top + 1):
                            G[n] = (B2 ** (n + 1) - A2 ** (n + 1)) / (n + 1)
                    else:
                        cm = mpmath.mpf(sp.N(c, dps + guard + 20))
                        ea, eb = mpmath.exp(-cm * A2**2), mpmath.exp(-cm * B2**2)
                        r = mpmath.sqrt(cm)
                        G[0] = mpmath.sqrt(mpmath.pi) / (2 * r) * (mpmath.erf(r * B2) - mpmath.erf(r * A2))
                        if top >= 1:
                            G[1] = (ea - eb) / (2 * cm)
                        for n in range(2, top + 1):
                            G[n] = (A2 ** (n - 1) * ea - B2 ** (n - 1) * eb) / (2 * cm) + (n - 1) / (2 * cm) * G[n - 2]
                    for p in range(p_max + 1):
                        out[p] += shift * sum(Pc[i] * G[p + i] for i in range(len(Pc)) if Pc[i] != 0)
            return [+v for v in out]
        f = sp.lambdify(q, expr, "mpmath")
        return [mpmath.quad(lambda x, p=p: x**p * f(x), [A, Bv]) for p in range(p_max + 1)]
