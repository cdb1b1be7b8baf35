"""Atomic file writing, shared by every stage.

A file is written under a temporary name in the same folder and renamed
onto its final name only when complete (``os.replace`` is atomic on POSIX),
so a crash, a kill or a full disk never leaves a half-written file under
the final name and never destroys the previous version.
"""
from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path


@contextlib.contextmanager
def atomic_path(path, *, suffix: str | None = None):
    """Yield a temporary path beside ``path``; on success, fsync and rename
    it onto ``path``; on an exception, remove it and re-raise."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.tmp-", suffix=suffix or path.suffix, dir=folder)
    os.close(fd)
    # mkstemp makes the file private (0600); give it the permissions a plain
    # open() would (0666 less the umask)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    try:
        yield Path(tmp)
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        # name the file the user knows (writers such as pyarrow's name none,
        # and the temporary name is gone once this returns)
        if exc.filename is None or str(exc.filename) == tmp:
            exc.filename = str(path)
        raise
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def save_figure(fig, path, *, dpi: int = 120) -> None:
    """Write a matplotlib figure atomically (PNG unless the suffix says otherwise)."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight", format=(Path(path).suffix[1:] or "png"))
