"""Only the optional C accelerator lives here; everything else is in pyproject.toml."""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension("mocapterm._speedups", ["src/mocapterm/_speedups.c"], optional=True,
                  extra_compile_args=["-O3"]),
    ],
)
