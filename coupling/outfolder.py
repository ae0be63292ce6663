"""The output folder of a run: refused before any work where none can be made, and one
writer at a time.

``usable``: a path that is a file, lies under a file, or whose nearest existing folder cannot
be written is refused (FolderError, exit status 2) before the case is run.

``hold``: an exclusive lock held for the whole run.  Two runs into one folder (a batch job
submitted twice, a second terminal) would interleave their checkpoints and summaries without
a word.  The lock is ``fcntl.flock`` on a hidden file beside the folder, ``.<name>.lock``:
beside it, not in it, so that ``--force`` can replace the folder while the lock stays held.
The operating system releases it when the process ends, however it ends, so a killed run
leaves no stale lock (only the empty file, which the next run takes over).  A run that ends
in Python removes the file while it still holds the lock, and the folders it made for it if
they are still empty; a run that locked a file of the name in the meantime sees that the name
no longer leads to its file, and locks the new one instead (the usual inode check).
"""

from __future__ import annotations

import contextlib
import fcntl
import os
from pathlib import Path


class FolderError(Exception):
    """No output folder can be made or written there (a user error: exit status 2)."""


class FolderBusy(FolderError):
    """Another process holds the folder's lock (the message names it)."""


def usable(out: Path) -> Path:
    """`out`, or FolderError where no output folder can be made there: it is a file, a folder
    above it is a file, or the nearest existing folder above it cannot be written."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise FolderError(f"{out}: is a file, not an output folder")
    up = out
    while not up.exists() and up.parent != up:
        up = up.parent
    if up.exists() and not up.is_dir():
        raise FolderError(f"{out}: cannot be made, {up} is a file")
    if up.exists() and not os.access(up, os.W_OK | os.X_OK):
        raise FolderError(f"{out}: cannot be made or written, {up} is not writable")
    return out


def lock_path(out: Path) -> Path:
    out = Path(out)
    return out.with_name(f".{out.name}.lock") if out.name else out / ".bfsim.lock"   # a root has no name


def _open(path: Path) -> int:
    return os.open(path, os.O_RDWR | os.O_CREAT, 0o644)


@contextlib.contextmanager
def hold(out: Path):
    """Hold the lock of output folder ``out`` for the block; FolderBusy at once if it is taken."""
    out_abs = Path(os.path.abspath(out))
    path = lock_path(out_abs)
    made = [d for d in (path.parent, *path.parent.parents) if not d.exists()]
    path.parent.mkdir(parents=True, exist_ok=True)
    while True:
        try:
            fd = _open(path)
        except PermissionError:    # a writable folder under a read-only one: the lock goes inside
            path = out_abs / ".bfsim.lock"
            fd = _open(path)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 64, 0).decode(errors="replace").strip() or "another process"
            os.close(fd)
            raise FolderBusy(f"{out}: another bfsim run is writing there ({holder}); wait for it to end, "
                             "or use --out for another folder") from None
        try:
            same = os.stat(path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)               # the holder removed the file as it ended: lock the new one
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"pid {os.getpid()}".encode(), 0)
        yield path
    finally:
        with contextlib.suppress(OSError):
            os.unlink(path)        # while still held (see the module docstring)
        os.close(fd)               # releases the lock
        for d in made:             # innermost first; a folder the run has filled stays
            with contextlib.suppress(OSError):
                d.rmdir()
