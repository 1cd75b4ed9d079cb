"""One digest of the package's source: the key of its compiled kernels' cache.

A SHA-256 of the relative path and bytes of every ``.py`` file of the package (about 10 ms).
Its own module, free of numba, so that the workflow's main process can name the kernels'
cache (rule ``compile_kernels``, ``workflow/rules/kernels.smk``) without loading the compiler;
:mod:`lunarnav.core.jit` keys its cache folder by it.
"""

import hashlib
from pathlib import Path

__all__ = ["PACKAGE", "source_digest"]

#: The package's folder (``lunarnav/``).
PACKAGE = Path(__file__).resolve().parents[1]


def source_digest(root=PACKAGE):
    """SHA-256 (hex) of the relative path and bytes of every ``.py`` file under ``root``."""
    h = hashlib.sha256()
    for f in sorted(Path(root).rglob("*.py")):
        h.update(f.relative_to(root).as_posix().encode())
        h.update(b"\0")
        h.update(f.read_bytes())
    return h.hexdigest()
