"""The swimmer's runtime: body, fluid, control layers and the stroke file.

numba's on-disk cache (``cache=True``) checks only the file a kernel is
defined in, not the files of the kernels it calls (numba issue #1833): after
an edit to ``steering.py`` alone, the cached ``simulation._advance`` would go
on running the old steering code.  So every cached kernel here is dropped
whenever any source file of this package changes.
"""

import hashlib
from pathlib import Path


def _drop_stale_kernels() -> None:
    here = Path(__file__).parent
    digest = hashlib.sha1(b"".join(p.read_bytes() for p in sorted(here.glob("*.py")))).hexdigest()
    cache = here / "__pycache__"
    stamp = cache / "kernels.sha1"
    try:
        if stamp.read_text() == digest:
            return
    except OSError:
        pass
    try:  # a read-only install caches elsewhere, and is never edited
        for stale in cache.glob("*.nb[ic]"):
            stale.unlink(missing_ok=True)
        cache.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:
        pass


_drop_stale_kernels()
