"""Orders of the Laplacians on 2D and 3D lattices (symsph.derivation.poisson): the rule on
the line against the independent 1D Euler-Maclaurin analysis, the singularities it reads,
the continuum's series against its quadrature and the ``derive-orders --lattice`` table
(the fitted slopes are in ``test_lattice_slopes.py``)."""

import json

import pytest
import sympy as sp

import symsph
from symsph.analysis.lattice_dispersion import LatticeDispersion
from symsph.definitions.kernels import KERNELS
from symsph.definitions.radial import member
from symsph.definitions.vector_schemes import VECTOR_SCHEMES, vector_scheme
from symsph.derivation.poisson import K, lattice_orders
from symsph.studies.cli import derive_orders_main


@pytest.mark.slow
@pytest.mark.parametrize("scheme", VECTOR_SCHEMES)
def test_on_the_line_the_rule_gives_the_1d_generic_orders(scheme):
    # two derivations that share nothing but the kernels: Euler-Maclaurin per piece (1D,
    # non-integer 1/phi) and the Poisson-summation singularity rule at d = 1
    for kern in KERNELS:
        one = symsph.dispersion(scheme, kern).orders
        line = lattice_orders(vector_scheme(scheme), member(kern, 1))
        assert line.order_phi == one.order_phi_generic, (scheme, kern)
        assert (line.order_K, line.converges, line.unconditional) == (one.order_K, one.converges, one.unconditional)
        assert (line.condition is None) == (one.condition is None)
        if line.condition is not None:
            assert sp.simplify(line.condition - one.condition) == 0, (scheme, kern)


def test_the_orders_read_from_the_kernels_singularities():
    # 2D Wendland C2 (1-q)^4 (1+4q): lap W's second derivative jumps at the edge ->
    # 2 + 1 + 1/2; Brookshaw's w'/r one derivative smoother -> 9/2; the direct form's
    # operator on u = 1 has |x| at the origin -> phi^(d+1), conditional on K^2 phi^3
    d = LatticeDispersion("difference", "wendland_c2", "square")
    assert (d.order_phi, d.order_K, d.unconditional) == (sp.Rational(7, 2), 2, True)
    assert LatticeDispersion("brookshaw", "wendland_c2", "hexagonal").order_phi == sp.Rational(9, 2)
    direct = LatticeDispersion("direct", "wendland_c2", "square")
    assert not direct.unconditional and direct.converges
    assert direct.condition == K**2 * sp.Symbol("phi", positive=True) ** 3
    assert direct.orders.singularities[0].part == "constant" and direct.orders.singularities[0].location == 0
    # the cubic spline's knot at q = 1/2 sets its order, not the edge
    cubic = LatticeDispersion("difference", "cubic_spline", "cubic").orders
    assert cubic.order_phi == 3 and cubic.singularities[0].location == sp.Rational(1, 2)
    assert not cubic.absolutely_convergent  # order 3 = d: the log-marginal case is flagged
    # truncated Gaussians are not consistent Laplacians (w'(1) != 0)
    assert not LatticeDispersion("difference", "gaussian", "square").converges


@pytest.mark.parametrize(
    "scheme, kern, lat",
    [
        ("difference", "wendland_c2", "square"),
        ("nested", "cubic_spline", "cubic"),
        ("brookshaw", "quintic_spline", "hexagonal"),
        ("direct", "wendland_c4", "fcc"),
    ],
)
def test_the_continuum_series_against_the_quadrature(scheme, kern, lat):
    # M_0 - 1 = leading (1 + c kappa^2 + ...): the relative remainder must fall by 4 per
    # doubling of K (kappa^2), to the O(kappa^2) correction of that ratio (< 1e-3 here)
    d = LatticeDispersion(scheme, kern, lat)
    rest = []
    for Kv in (250, 500, 1000):
        lead = sp.N(d.continuum_leading.subs(K, Kv), 40)
        rest.append(float((d.continuum(Kv, precision=40) - 1) / lead - 1))
    assert abs(rest[0] / rest[1] - 4) < 1e-2 and abs(rest[1] / rest[2] - 4) < 1e-2


def test_derive_orders_lattice_table_and_json(capsys):
    assert derive_orders_main(["--lattice", "square", "--scheme", "brookshaw", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "brookshaw  wendland_c2     9/2        r=1" in out and "Not on this lattice: cubic_spline_ho4" in out
    assert derive_orders_main(["--lattice", "fcc", "--scheme", "difference", "--kernel", "cubic_spline", "--json"]) == 0
    (row,) = json.loads(capsys.readouterr().out)
    assert (row["lattice"], row["order_phi"], row["absolutely_convergent"]) == ("fcc", "3", False)
    assert row["singularities"][0]["location"] == "1/2"
    assert derive_orders_main(["--lattice", "cubic", "--kernel", "wendland_c2_ho4", "--quiet"]) == 2
    assert "no 3-dimensional member" in capsys.readouterr().err
    args = ["--lattice", "all", "--scheme", "difference", "--kernel", "wendland_c2", "--json", "--quiet"]
    assert derive_orders_main(args) == 0
    rows = json.loads(capsys.readouterr().out)
    # the envelope orders per dimension: 2 (line, generic spacing), 7/2 (2D), 4 (3D)
    assert [(r["lattice"], r["order_phi"]) for r in rows] == [
        ("line", "2"),
        ("square", "7/2"),
        ("hexagonal", "7/2"),
        ("cubic", "4"),
        ("bcc", "4"),
        ("fcc", "4"),
    ]
    with pytest.raises(SystemExit) as stop:  # argparse's own one-line error
        derive_orders_main(["--lattice", "square", "--sound"])
    assert stop.value.code == 2 and "--lattice is for the Laplacian table" in capsys.readouterr().err
