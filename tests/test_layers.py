"""The package is layered: every import points down (checked on the source, imports inside
functions included), and the particle code shares no derivation code."""

import ast
from pathlib import Path

import symsph

ROOT = Path(symsph.__file__).resolve().parent

#: bottom to top; a module may import modules of lower layers and the modules listed before it
#: in its own layer
LAYERS = [
    ("core", ["errors", "values", "symbols", "bernoulli", "validate", "geometry", "integrators", "cache", "settings"]),
    ("definitions", ["_integrals", "kernels", "radial", "lattices", "schemes", "vector_schemes", "systems"]),
    ("derivation", ["lattice", "asymptotics", "linearise", "fourier_nd", "poisson"]),
    ("numeric", ["native", "folded", "trigpoly", "small", "evaluator", "reference"]),
    (
        "analysis",
        [
            "lattice_dispersion",
            "lattice_stability",
            "dispersion",
            "stability",
            "sound_stability",
            "sound",
            "resolution",
            "sound_dissipation",
            "codes",
            "advice",
        ],
    ),
    ("simulate", ["particles", "diffusion", "diffusion_nd", "sound", "finite_amplitude"]),
    (
        "studies",
        [
            "console",
            "latex",
            "records",
            "parallel",
            "figures",
            "practical",
            "claims",
            "scenes",
            "cli",
            "report_sound",
            "report_lattices",
            "report",
        ],
    ),
]
#: the particle code may use only these (kernel values, the geometry rule, integrators, validator)
# kernel values and lattice geometry only (the d-dimensional members and the lattices are definitions)
SIMULATE_MAY_USE = {
    "core",
    "definitions.kernels",
    "definitions._integrals",
    "definitions.radial",
    "definitions.lattices",
}


def _order():
    order = {}
    for rank, (pkg, modules) in enumerate(LAYERS):
        for pos, mod in enumerate(modules):
            order[f"{pkg}.{mod}"] = (rank, pos)
        order[pkg] = (rank, -1)  # the package's __init__
    return order


def _modules():
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT).with_suffix("")
        parts = rel.parts
        if parts == ("__init__",):
            continue
        name = ".".join(parts[:-1]) if parts[-1] == "__init__" else ".".join(parts)
        yield name, path


def _imports(name, path):
    """Dotted names (relative to ``symsph``) of every symsph module imported by a module."""
    tree = ast.parse(path.read_text())
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                target = base + (node.module.split(".") if node.module else [])
            elif node.module and node.module.startswith("symsph"):
                target = node.module.split(".")[1:]
            else:
                continue
            if node.module is None or (node.level and not node.module):
                for alias in node.names:  # from . import x / from .. import x
                    found.add(".".join(target + [alias.name]))
            else:
                found.add(".".join(target))
                for alias in node.names:
                    candidate = ".".join(target + [alias.name])
                    if (ROOT / Path(*candidate.split("."))).with_suffix(".py").exists():
                        found.add(candidate)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("symsph."):
                    found.add(".".join(alias.name.split(".")[1:]))
    # the package's version string is defined before anything is imported: not a dependency
    return {t for t in found if t and t != name and t != "__version__"}


def _rank(target, order):
    if target in order:
        return order[target]
    head = target.split(".")[0]
    return order.get(head)


def test_every_module_is_in_a_layer():
    # the parser sees relative, absolute and function-level imports
    cli = dict(_modules())["studies.cli"]
    assert {"core.cache", "core.errors", "studies.records"} <= _imports("studies.cli", cli)
    order = _order()
    missing = [name for name, _ in _modules() if name not in order]
    assert not missing, f"modules not assigned to a layer: {missing}"


def test_imports_point_down():
    order = _order()
    upward = []
    for name, path in _modules():
        mine = order[name]
        for target in _imports(name, path):
            rank = _rank(target, order)
            assert rank is not None, (name, target)
            if target.startswith(name + "."):
                continue  # a package's __init__ gathers its own modules
            if rank[0] > mine[0] or (rank[0] == mine[0] and rank[1] >= mine[1] and target != name.split(".")[0]):
                upward.append(f"{name} -> {target}")
    assert not upward, "imports that point up or sideways: " + ", ".join(upward)


def test_particle_code_shares_no_derivation_code():
    for name, path in _modules():
        if not name.startswith("simulate"):
            continue
        for target in _imports(name, path):
            if target.startswith("simulate"):
                continue
            assert target == "core" or target.startswith("core.") or target in SIMULATE_MAY_USE, (
                f"{name} imports {target}"
            )


def test_import_does_not_load_the_heavy_layers():
    import subprocess
    import sys

    code = (
        "import sys, symsph; heavy = [m for m in sys.modules if m.startswith(('symsph.numeric', "
        "'symsph.analysis', 'symsph.studies', 'symsph.simulate', 'numba', 'matplotlib'))]; print(heavy)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]", out
