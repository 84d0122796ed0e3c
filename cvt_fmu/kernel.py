"""The compiled dynamics kernel (cvt_fmu/_kernel): load it and check its declared layout.

The library is built with the wheel (``setup.py``) and reports the hash of the sources it was built from; a
library that does not match the present sources (a checkout whose C code was edited) is rebuilt into the cache
with the system C compiler (:func:`cvt_fmu.binaries.library`). Its interface (cvt_kernel.h) declares the names and
order of the inputs, outputs, state, parameters and design scalars once; :func:`load_kernel` checks them against
the Python declarations it is given, so that a reordered or renamed field cannot pass silently.
"""

from __future__ import annotations

import ctypes
import functools
from collections.abc import Iterable
from pathlib import Path

from .binaries import library

__all__ = ["load_kernel", "LAYOUT_KINDS", "KernelLibrary"]

LAYOUT_KINDS = ("input", "output", "state", "parameter", "design", "grid", "deferred")
_P = ctypes.POINTER(ctypes.c_double)
_D, _I, _S, _V = ctypes.c_double, ctypes.c_int, ctypes.c_size_t, ctypes.c_void_p


class KernelLibrary:
    """The loaded kernel: its ctypes functions and its layout (``layout[kind]`` = names in order)."""

    def __init__(self, path: Path):
        lib = ctypes.CDLL(str(path))
        lib.cvtfmu_build_hash.restype = ctypes.c_char_p
        lib.cvt_layout.argtypes = [_I, _I]
        lib.cvt_layout.restype = ctypes.c_char_p
        lib.cvt_model_size.restype = _S
        lib.cvt_model_init.argtypes = [_V, _V, _S, _P, _P, _P, _S, ctypes.c_char_p, _I]
        lib.cvt_model_init.restype = _I
        lib.cvt_initial_state.argtypes = [_V, _P, _D, _D]
        lib.cvt_initial_state.restype = None
        lib.cvt_step.argtypes = [_V, _P, _P, _D, _P, _V, ctypes.c_char_p, _I]  # no CvtStep: every output
        lib.cvt_step.restype = _I
        lib.cvt_contact_traction.argtypes = [_V, _I, _D, _D, _D, _D, _D, _D, _P]
        lib.cvt_contact_traction.restype = None
        lib.cvt_notice.argtypes = [_V, _V, _V, ctypes.c_char_p, _I]
        lib.cvt_notice.restype = _I
        lib.cvt_tilt_for_ratio.argtypes = [_V, _D]
        lib.cvt_tilt_for_ratio.restype = _D
        lib.cvt_warm_up.argtypes = [_P, _P, _I, _P, _P, _P, _D, _P, _P, _P]
        lib.cvt_warm_up.restype = None
        self.lib, self.path = lib, path
        self.build_hash = lib.cvtfmu_build_hash().decode()
        self.layout = {}
        for kind_index, kind in enumerate(LAYOUT_KINDS):
            names, i = [], 0
            while (name := lib.cvt_layout(kind_index, i)) is not None:
                names.append(name.decode())
                i += 1
            self.layout[kind] = tuple(names)

    def check(self, kind: str, names: Iterable[str]) -> None:
        """Raise RuntimeError unless the kernel's ``kind`` layout is exactly ``names`` (same order)."""
        ours, theirs = tuple(names), self.layout[kind]
        if ours != theirs:
            diff = next((i for i, (a, b) in enumerate(zip(ours, theirs)) if a != b), min(len(ours), len(theirs)))
            raise RuntimeError(f"the dynamics kernel at {self.path} does not match its Python declaration: {kind} "
                               f"{diff} is {theirs[diff] if diff < len(theirs) else 'missing'!s} in C and "
                               f"{ours[diff] if diff < len(ours) else 'missing'!s} in Python "
                               f"({len(theirs)} and {len(ours)} {kind}s)")


def load_kernel(expected: dict | None = None) -> KernelLibrary:
    """The kernel library, built from the present sources (loaded once per process), with its layout checked
    against ``expected`` (kind -> names, for the kinds the caller declares)."""
    lib = _kernel()
    for kind, names in (expected or {}).items():
        lib.check(kind, names)
    return lib


@functools.cache
def _kernel() -> KernelLibrary:
    return KernelLibrary(library("kernel"))
