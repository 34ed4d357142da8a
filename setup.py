"""Only the optional C accelerators live here; everything else is in pyproject.toml."""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension("mocapterm._speedups", ["src/mocapterm/_speedups.c"], optional=True,
                  extra_compile_args=["-O3"]),
        # -ffp-contract=off: no fused multiply-adds, so decodes equal the numpy decoder's;
        # -fno-math-errno: sqrt inline (its results are the same)
        Extension("mocapterm._vbr_speedups", ["src/mocapterm/_vbr_speedups.c"], optional=True,
                  extra_compile_args=["-O3", "-ffp-contract=off", "-fno-math-errno"]),
    ],
)
