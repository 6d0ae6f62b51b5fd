"""Complex arithmetic of numpy inside compiled kernels.

numpy divides complex numbers by Smith's method with the reciprocal of the denominator; a
kernel that must give the bits of a numpy computation divides with :func:`numpy_div`. The
kernels inline it, and numba's cache tracks each kernel's own file only: after a change here,
clear the ``__pycache__`` of the modules that import it (``compliant.robust`` and
``compliant._rational_kernel``).
"""

from __future__ import annotations

import numba

__all__ = ["numpy_div"]


@numba.njit(inline="always", cache=True, error_model="numpy", nogil=True)
def numpy_div(a: complex, b: complex) -> complex:
    """a / b as numpy divides complex numbers (Smith's method, reciprocal denominator)."""
    ar, ai, br, bi = a.real, a.imag, b.real, b.imag
    abr, abi = abs(br), abs(bi)
    if abr >= abi:
        if abr == 0.0 and abi == 0.0:
            return complex(ar / abr, ai / abr)
        rat = bi / br
        scl = 1.0 / (br + bi * rat)
        return complex((ar + ai * rat) * scl, (ai - ar * rat) * scl)
    rat = br / bi
    scl = 1.0 / (bi + br * rat)
    return complex((ar * rat + ai) * scl, (ai * rat - ar) * scl)
