"""One writer per output folder: an exclusive lock held for the whole run.

Two runs into one folder (a batch job submitted twice, a second terminal) would interleave
their checkpoints and summaries without a word.  The lock is ``fcntl.flock`` on a hidden
file beside the folder, ``.<name>.lock``: beside it, not in it, so that ``--force`` can
replace the folder while the lock stays held.  The operating system releases it when the
process ends, however it ends, so a killed run leaves no stale lock (only the empty file,
which the next run takes over).  A run that ends in Python removes the file while it still
holds the lock; a run that locked a file of the name in the meantime sees that the name no
longer leads to its file, and locks the new one instead (the usual inode check).
"""

from __future__ import annotations

import contextlib
import fcntl
import os
from pathlib import Path


class FolderBusy(Exception):
    """Another process holds the folder's lock (the message names it)."""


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
