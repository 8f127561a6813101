"""numba kernels of one declared signature, compiled when first used instead of when their module is imported.

``numba.njit(signature, cache=True)`` compiles its kernel (or loads it from numba's cache) as the module
is imported: seconds of compiling, or cache files read, for every program that imports the module. Such
a kernel is declared ``@njit(cache=True)`` instead and passed through :func:`typed` with its signature
where it is used; it is then exactly the kernel the eager declaration made, one compiled signature and
no other, from the same cache files.
"""

from __future__ import annotations

from functools import cache


@cache
def typed(kernel, signature):
    """``kernel`` (a ``numba.njit`` dispatcher) compiled for ``signature`` (a numba signature or its string)
    and for no other argument types from then on, as ``njit(signature)`` makes it; returns it.

    The first call compiles, or loads numba's cache; a later one returns the kernel at once.
    """
    kernel.compile(signature)
    kernel.disable_compile()
    return kernel
