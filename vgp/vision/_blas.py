"""Run numpy's OpenBLAS on one thread for a while (training the small letter network,
reading a frame).

With the tiny matrices of mini-batch training, OpenBLAS's worker threads cost more than they
save (ten times slower seen on a busy 2-core machine), and one thread also makes the
floating-point sums independent of the core count. A frame's (N, 3) point products are no
better: 28 ms of CPU per port frame with two threads on a loaded machine, 4 ms with one.
There is no numpy API for this, so the loaded library is found in ``/proc/self/maps`` and its
``*_set_num_threads*`` symbol called through ctypes; where that fails (another OS, another
BLAS) nothing changes.
"""

from __future__ import annotations

import ctypes
import re
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from functools import lru_cache
from pathlib import Path

_NAMES = ("scipy_openblas_{}_num_threads64_", "openblas_{}_num_threads64_",
          "scipy_openblas_{}_num_threads", "openblas_{}_num_threads")


@lru_cache(maxsize=1)  # the loaded library does not change
def _openblas() -> tuple[Callable[[int], object], Callable[[], int]] | None:
    try:
        maps = Path("/proc/self/maps").read_text()
    except OSError:
        return None
    for lib_path in sorted(set(re.findall(r"(/\S*openblas\S*\.so\S*)", maps))):
        try:
            lib = ctypes.CDLL(lib_path)
        except OSError:
            continue
        for pattern in _NAMES:
            setter = getattr(lib, pattern.format("set"), None)
            getter = getattr(lib, pattern.format("get"), None)
            if setter is not None and getter is not None:
                getter.restype = ctypes.c_int
                return setter, getter
    return None


@contextmanager
def single_thread_blas() -> Iterator[None]:
    """Inside the block numpy's OpenBLAS uses one thread; the old count is restored after."""
    funcs = _openblas()
    if funcs is None:
        yield
        return
    setter, getter = funcs
    before = int(getter())
    setter(1)
    try:
        yield
    finally:
        setter(before)
