"""Test-session settings that must be in place before numpy is imported.

The notebooks' printed numbers are compared digit for digit (nbval), and a few of them sit on
discrete choices (a contour's first sample, the smallest band of a sweep) that an ulp can tip.
numpy's AVX-512 loops (sums, sin, cos) and OpenBLAS's AVX-512 kernels round differently from
their AVX2 versions, so the suite runs both on their AVX2 code paths on every x86-64 CPU: the
numbers recorded in the notebooks are then the same on a CPU with AVX-512 as on one without.
The notebook kernels inherit these settings from the test process.
"""

import os

os.environ.setdefault("NPY_DISABLE_CPU_FEATURES", "X86_V4 AVX512_ICL AVX512_SPR")
os.environ.setdefault("OPENBLAS_CORETYPE", "Haswell")
