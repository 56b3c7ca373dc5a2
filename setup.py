"""Build the compiled kernels of symsph's float evaluators (plain C, loaded with ctypes).

Everything else is declared in pyproject.toml.  The library has no Python entry point;
symsph.numeric.native loads it (or, in a bare source checkout, compiles it on first use).
"""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "symsph.numeric._kernels",
            ["symsph/numeric/_kernels.c"],
            extra_compile_args=["-O2", "-ffp-contract=off", "-fno-fast-math"],
            libraries=["m"],
        )
    ]
)
