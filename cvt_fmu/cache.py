"""The on-disk cache (contact tables, designs, built FMUs) and the content hashes its entries are keyed on.

Every entry is keyed on the content of the code that fills it (:func:`source_hash` of the modules involved) and on
its inputs, never on a hand-bumped version: editing the physics makes new tables, editing nothing reuses them.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

__all__ = ["cache_dir", "source_hash"]


def cache_dir() -> Path:
    """Directory of the cache: $CVT_FMU_CACHE, else $XDG_CACHE_HOME/cvt-fmu, else ~/.cache/cvt-fmu."""
    env = os.environ.get("CVT_FMU_CACHE")
    if env:
        return Path(env)
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "cvt-fmu"


def source_hash(*files: str | os.PathLike) -> str:
    """Hash (16 hex digits) of the content of the files (paths relative to this package, or absolute)."""
    root = Path(__file__).parent
    h = hashlib.sha256()
    for f in sorted(str(f) for f in files):
        h.update(f.encode() + b"\0" + (root / f).read_bytes())
    return h.hexdigest()[:16]
