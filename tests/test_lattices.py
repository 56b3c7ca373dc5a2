"""The lattices (issue 25's first brick): geometry, volumes, neighbour numbers, misuse."""

import math

import numpy as np
import pytest
import sympy as sp

import symsph
from symsph.definitions.lattices import LATTICES, Lattice, lattice, unit_ball_volume

#: (dimension, coordination number, exact volume per particle in dx^d) from the issue
EXPECTED = {
    "line": (1, 2, 1),
    "square": (2, 4, 1),
    "hexagonal": (2, 6, sp.sqrt(3) / 2),
    "cubic": (3, 6, 1),
    "bcc": (3, 8, 4 / (3 * sp.sqrt(3))),
    "fcc": (3, 12, 1 / sp.sqrt(2)),
}


def test_six_lattices():
    assert LATTICES == ("line", "square", "hexagonal", "cubic", "bcc", "fcc")


@pytest.mark.parametrize("name", LATTICES)
def test_geometry(name):
    lat = lattice(name)
    d, z, volume = EXPECTED[name]
    assert lat.dimension == d and lat.coordination == z
    assert sp.simplify(lat.volume - volume) == 0
    assert min(np.linalg.norm(lat.points(2.0), axis=1)) == pytest.approx(1.0, abs=1e-14)
    # the reciprocal vectors: a_i . b_j = 2 pi delta_ij (float rounding of a d x d inverse)
    assert np.allclose(lat.matrix @ lat.reciprocal.T, 2 * np.pi * np.eye(d), atol=1e-13)


@pytest.mark.parametrize("name", LATTICES)
def test_a_ball_holds_its_volume_over_V_up_to_a_surface_layer(name):
    lat = lattice(name)
    d = lat.dimension
    for radius in (5.5, 12.3):
        count = len(lat.points(radius)) + 1  # the centre particle too
        expected = float(unit_ball_volume(d)) * radius**d / float(lat.volume)
        # points within one cell of the sphere can fall either side: at most the volume of
        # a shell of half-width (largest cell diameter) over V
        cell = float(np.linalg.norm(np.abs(lat.matrix).sum(axis=0)))
        shell = float(unit_ball_volume(d)) * ((radius + cell) ** d - max(radius - cell, 0) ** d) / float(lat.volume)
        assert abs(count - expected) <= shell, (radius, count, expected)


def test_neighbour_numbers_and_code_units():
    sq, cub = lattice("square"), lattice("cubic")
    assert sq.neighbour_number(0.1) == pytest.approx(math.pi * 100, rel=1e-15)
    assert cub.neighbour_number(0.5) == pytest.approx(4 * math.pi / 3 * 8, rel=1e-15)
    for name in LATTICES:
        lat = lattice(name)
        assert lat.phi_for_neighbour_number(lat.neighbour_number(0.137)) == pytest.approx(0.137, rel=1e-14)
    # PySPH's cubic spline: support 2 h_code, so h_code/dx = 1/(2 phi)
    assert Lattice.h_over_dx(0.25, 2) == 2.0


def test_a_user_lattice_is_a_declaration():
    rect = Lattice("rectangular", ((1, 0), (0, 2)), 4)
    assert rect.volume == 2 and rect.coordination == 2
    with pytest.raises(symsph.DomainError, match="nearest neighbour is at 0.5"):
        Lattice("small", ((sp.Rational(1, 2), 0), (0, 1)), 4)
    with pytest.raises(symsph.DomainError, match="linearly dependent"):
        Lattice("flat", ((1, 0), (2, 0)), 4)
    with pytest.raises(symsph.DomainError, match="length d"):
        Lattice("odd", ((1, 0), (0, 1, 0)), 4)


def test_unknown_lattice_is_one_line_with_a_suggestion():
    with pytest.raises(symsph.UnknownNameError, match=r"did you mean 'hexagonal'\?"):
        lattice("hexagonl")
