"""The on-disk cache (contact tables, designs, built FMUs) and the content hashes its entries are keyed on.

Every entry is keyed on the content of the code that fills it (:func:`source_hash` of the modules involved) and on
its inputs, never on a hand-bumped version: editing the physics makes new tables, editing nothing reuses them.
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import os
from pathlib import Path

from . import csources

__all__ = ["cache_dir", "source_hash", "library", "build_hash", "per_file_state", "store"]


def cache_dir() -> Path:
    """Directory of the cache: $CVT_FMU_CACHE, else $XDG_CACHE_HOME/cvt-fmu, else ~/.cache/cvt-fmu."""
    env = os.environ.get("CVT_FMU_CACHE")
    if env:
        return Path(env)
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "cvt-fmu"


def store(path: Path, write) -> Path | None:
    """Put an entry into the cache: ``write(tmp)`` writes it to a temporary file beside ``path``, renamed into
    place (atomic: a reader never sees half an entry). Returns the path, or None when the cache is not writable (a
    read-only cache only costs the recomputation next time)."""
    tmp = path.with_name(f"{path.stem}.{os.getpid()}.tmp{path.suffix}")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write(tmp)
        os.replace(tmp, path)
    except OSError:
        return None
    return path


def per_file_state(function):
    """Memoise ``function(*paths)`` in this process on the paths and the files' state (modification time and
    size): a file that changes is read again. For readers of data and source files that many calls share."""
    cached = functools.lru_cache(maxsize=256)(lambda *key: function(*key[0::2]))

    def wrapper(*paths):
        key = []
        for p in paths:
            st = os.stat(p)
            key += [os.fspath(p), (st.st_mtime_ns, st.st_size)]
        return cached(*key)

    return functools.wraps(function)(wrapper)


def source_hash(*files: str | os.PathLike) -> str:
    """Hash (16 hex digits) of the content of the files (paths relative to this package, or absolute)."""
    root = Path(__file__).parent
    return _content_hash(*(str(root / f) for f in sorted(str(f) for f in files)))


@per_file_state
def _content_hash(*paths) -> str:
    root = str(Path(__file__).parent)
    h = hashlib.sha256()
    for f in paths:
        rel = os.path.relpath(f, root) if f.startswith(root) else f
        h.update(rel.encode() + b"\0" + Path(f).read_bytes())
    return h.hexdigest()[:16]


def build_hash(path: str | os.PathLike) -> str:
    """The source hash a project binary reports (``cvtfmu_build_hash``); '' for a binary that reports none."""
    lib = ctypes.CDLL(str(path))
    if not hasattr(lib, "cvtfmu_build_hash"):
        return ""
    lib.cvtfmu_build_hash.restype = ctypes.c_char_p
    return lib.cvtfmu_build_hash().decode()


def library(name: str) -> Path:
    """The shared library of binary ``name`` (:data:`cvt_fmu.csources.BINARIES`) for this machine, built from the
    present sources: the one in the package (built with the wheel), else one in the cache, else one compiled into
    the cache with the system C compiler. Raises RuntimeError when none can be had."""
    want = csources.digest(name)
    packaged = csources.ROOT / csources.library_file(csources.BINARIES[name]["library"])
    if packaged.exists() and build_hash(packaged) == want:
        return packaged
    cached = cache_dir() / "binaries" / want / packaged.name
    if cached.exists():
        return cached
    if csources.find_compiler() is None:
        raise RuntimeError(f"the library {packaged} is missing or was built from other sources, and no C compiler was "
                           "found to rebuild it: reinstall cvt-fmu (pip install .) or set $CC")
    return csources.compile_binary(name, cached)
