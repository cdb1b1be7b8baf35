"""Atomic file writing, shared by every stage.

A file is written under a temporary name in the same folder and renamed
onto its final name only when complete (``os.replace`` is atomic on POSIX),
so a crash, a kill or a full disk never leaves a half-written file under
the final name and never destroys the previous version.
"""
from __future__ import annotations

import contextlib
import os
import shutil
import socket
import tempfile
from pathlib import Path


def _host() -> str:
    return "".join(c if c.isalnum() else "_" for c in socket.gethostname())[:32] or "host"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    return True


def remove_stale_temporaries(path) -> list[Path]:
    """Remove the temporaries of ``path`` that a killed writer left behind.

    A temporary is named ``.<name>.tmp-<host>-<pid>-<random><suffix>``; one
    written on this host by a process that no longer runs is removed (a
    kill -9 gives its writer no chance to).  Temporaries of live processes,
    of other hosts (a cluster writing into a shared folder) and of other
    names are left alone.  Returns the files removed."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    prefix = f".{path.name}.tmp-{_host()}-"
    removed = []
    try:
        names = [n for n in os.listdir(folder) if n.startswith(prefix)]
    except OSError:
        return removed
    for n in names:
        pid = n[len(prefix):].split("-", 1)[0]
        if pid.isdigit() and int(pid) != os.getpid() and not _alive(int(pid)):
            with contextlib.suppress(OSError):
                if os.path.isdir(folder / n) and not os.path.islink(folder / n):
                    shutil.rmtree(folder / n)          # a folder of atomic_folder
                else:
                    os.remove(folder / n)
                removed.append(folder / n)
    return removed


@contextlib.contextmanager
def atomic_path(path, *, suffix: str | None = None):
    """Yield a temporary path beside ``path``; on success, fsync and rename
    it onto ``path``; on an exception, remove it and re-raise.  Temporaries
    of the same file left by a killed writer are removed first
    (:func:`remove_stale_temporaries`)."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    remove_stale_temporaries(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.tmp-{_host()}-{os.getpid()}-", suffix=suffix or path.suffix,
                               dir=folder)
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


@contextlib.contextmanager
def atomic_folder(path):
    """Yield a temporary folder beside ``path``; on success, fsync its files and put it in place of ``path``.

    The folder's version of :func:`atomic_path`: the files are written into
    ``.<name>.tmp-<host>-<pid>-<random>``, each synced, and the folder is
    renamed onto ``path``.  A folder already at ``path`` is first renamed
    aside under another temporary name and removed once the new one is in
    place, so that a crash leaves the old folder or the new one (or, between
    the two renames, the old one under its temporary name, which the next
    writer's :func:`remove_stale_temporaries` removes only if its writer is
    dead: the new one is then complete beside it), never half of one.  On an
    exception the temporary folder is removed and the exception re-raised.
    A file at ``path`` is an error (``FileExistsError``): it is not replaced
    by a folder."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if path.exists() and not path.is_dir():
        raise FileExistsError(17, "a file, not a folder, is in the way", str(path))
    remove_stale_temporaries(path)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.tmp-{_host()}-{os.getpid()}-", dir=folder))
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)
    try:
        yield tmp
        for q in tmp.iterdir():
            with open(q, "rb+") as f:
                os.fsync(f.fileno())
        if path.is_dir():
            old = Path(tempfile.mkdtemp(prefix=f".{path.name}.tmp-{_host()}-{os.getpid()}-", dir=folder))
            os.replace(path, old)              # an empty folder is replaced by a rename
            os.replace(tmp, path)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, path)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def save_figure(fig, path, *, dpi: int = 120) -> None:
    """Write a matplotlib figure atomically (PNG unless the suffix says otherwise)."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight", format=(Path(path).suffix[1:] or "png"))
