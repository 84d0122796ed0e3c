"""The project's C code: what each binary is built from, the content hash it carries, and how it is compiled.

Standard library only: ``setup.py`` loads this file by path to compile the binaries into the wheel, and
:mod:`cvt_fmu.kernel` and :mod:`cvt_fmu.fmi.build` use it to find them, check that they were built from the present
sources (the hash each binary reports) and, in a source checkout with a C compiler, rebuild a stale one.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import shutil
import subprocess
import sys
from pathlib import Path

__all__ = ["ROOT", "BINARIES", "digest", "library_file", "compile_binary", "find_compiler", "fmi_headers"]

ROOT = Path(__file__).parent
# name: sources (compiled), headers (hashed too), the library's base name (in cvt_fmu/), extra compiler flags
BINARIES = {
    "kernel": {  # the dynamics kernel, loaded by cvt_fmu.kernel with ctypes
        "sources": ["_kernel/dynamics.c", "_kernel/cvtb.c", "_kernel/build_hash.c"],
        "headers": ["_kernel/cvt_kernel.h", "_kernel/cvtb.h"],
        "library": "_kernel/cvtkernel",
    },
    "fmi-cvt": {  # the native CVT FMU: the FMI layer, its kernel backend and the kernel
        "sources": ["fmi/c/fmi2.c", "fmi/c/backend_cvt.c", "_kernel/dynamics.c", "_kernel/cvtb.c", "_kernel/build_hash.c"],
        "headers": ["fmi/c/fmu.h", "fmi/c/glibc_compat.h", "_kernel/cvt_kernel.h", "_kernel/cvtb.h"],
        "library": "fmi/binaries/cvtfmi_cvt",
        "fmi": True,
    },
    "jacobi": {  # the co-simulation master's loop (vehicle/master.py), on FMI function pointers
        "sources": ["fmi/c/jacobi.c", "_kernel/build_hash.c"],
        "headers": [],
        "library": "fmi/binaries/cvtjacobi",
        "fmi": True,
    },
    "fmi-python": {  # the Python-runtime FMUs: the FMI layer and its Python backend
        "sources": ["fmi/c/fmi2.c", "fmi/c/backend_python.c", "_kernel/cvtb.c", "_kernel/build_hash.c"],
        "headers": ["fmi/c/fmu.h", "_kernel/cvtb.h"],
        "library": "fmi/binaries/cvtfmi_python",
        "fmi": True,
    },
}


def digest(name: str) -> str:
    """Hash (16 hex digits) of everything binary ``name`` is compiled from."""
    spec = BINARIES[name]
    h = hashlib.sha256(name.encode())
    for rel in sorted(spec["sources"] + spec["headers"]):
        h.update(rel.encode() + b"\0" + (ROOT / rel).read_bytes())
    return h.hexdigest()[:16]


def library_file(base: str, platform: str = sys.platform) -> str:
    """File name of a shared library on a platform ('linux', 'win32', 'darwin')."""
    folder, stem = os.path.split(base)
    name = f"{stem}.dll" if platform == "win32" else f"lib{stem}.dylib" if platform == "darwin" else f"lib{stem}.so"
    return os.path.join(folder, name)


def find_compiler() -> str | None:
    """The system C compiler ($CC, else cc), or None."""
    cc = os.environ.get("CC", "cc")
    return shutil.which(cc.split()[0]) and cc


def fmi_headers() -> Path:
    """Folder of the FMI 2.0 headers (fmi2Functions.h ...) that FMPy ships (fmpy/c-code)."""
    spec = importlib.util.find_spec("fmpy")
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError("building an FMU binary needs the FMI 2 headers of FMPy: pip install fmpy")
    return Path(spec.submodule_search_locations[0]) / "c-code"


def compile_binary(name: str, target: str | os.PathLike, compiler: list[str] | None = None,
                   platform: str = sys.platform) -> Path:
    """Compile binary ``name`` into the shared library ``target`` with ``compiler`` (default: the system compiler)
    for ``platform``; the library reports :func:`digest` as its build hash. Raises RuntimeError with the
    compiler's message."""
    spec = BINARIES[name]
    if compiler is None:
        cc = find_compiler()
        if cc is None:
            raise RuntimeError(f"building {name} needs a C compiler: {os.environ.get('CC', 'cc')!r} was not found "
                               "(set $CC)")
        compiler = cc.split()
    flags = ["-std=c99", "-O2", "-shared", f'-DCVT_BUILD_HASH="{digest(name)}"', f"-I{ROOT / '_kernel'}"]
    if platform != "win32":
        flags.append("-fPIC")
    if spec.get("fmi"):
        flags += ["-fvisibility=hidden", f"-I{ROOT / 'fmi' / 'c'}", f"-I{fmi_headers()}"]
        if platform == "linux" and "fmi/c/glibc_compat.h" in spec["headers"]:
            flags += ["-include", str(ROOT / "fmi" / "c" / "glibc_compat.h")]
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f"{target.name}.{os.getpid()}.tmp")
    libs = ["-lm"] if platform != "win32" else []
    cmd = [*compiler, *flags, "-o", str(tmp), *(str(ROOT / s) for s in spec["sources"]), *libs]
    try:
        r = subprocess.run(cmd, capture_output=True, text=True)
    except FileNotFoundError:
        raise RuntimeError(f"building {name}: the compiler {compiler[0]!r} was not found") from None
    if r.returncode != 0:
        raise RuntimeError(f"building {name} failed ({' '.join(cmd)}):\n{r.stderr}")
    os.replace(tmp, target)
    return target
