"""Atomic file writes: a temporary file beside the target, then os.replace.

A reader (ParaView, a restarting run) sees either the old file or the complete new one,
never a partial one; if writing fails the temporary file is removed and the target is
left as it was.  The one implementation of the rule: coupling/atomic.py re-exports it
(charging/ may not import coupling/, so it lives here)."""

from __future__ import annotations

import os
import secrets
import signal
from collections.abc import Callable
from pathlib import Path


def temp_path(path: Path) -> Path:
    """A hidden temporary name in the target's folder, with the target's extension
    (writers such as VTK's choose the format by it)."""
    return path.with_name(f".{path.stem}.tmp{secrets.token_hex(4)}{path.suffix}")


def atomic_write(path: str | os.PathLike, write: Callable[[Path], None]) -> Path:
    """Run ``write(tmp)`` on a temporary file, then rename it onto ``path``; returns ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temp_path(path)
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def fault_point(name: str) -> None:
    """Test hook: BFSIM_KILL_AT=name[:count[:SIGNAL]] sends the process SIGNAL (default KILL;
    e.g. TERM, INT) the count-th time it passes here (restart and stop-request tests)."""
    spec = os.environ.get("BFSIM_KILL_AT")
    if not spec:
        return
    target, _, rest = spec.partition(":")
    if target != name:
        return
    count, _, sig = rest.partition(":")
    n = int(os.environ.get("_BFSIM_KILL_SEEN", "0")) + 1
    os.environ["_BFSIM_KILL_SEEN"] = str(n)
    if not sig and n >= int(count or 1):
        os.kill(os.getpid(), signal.SIGKILL)
    elif sig and n == int(count or 1):          # once: a second one would be a second signal
        os.kill(os.getpid(), getattr(signal, f"SIG{sig}"))


def unreadable_h5(path: str | os.PathLike) -> str | None:
    """Why the HDF5 file at `path` cannot be read in full (every attribute and dataset), or
    None if it can.  Atomic writes leave no partial file, but a copy cut short, a full disk
    under a tool that is not atomic, or a damaged disk can; a resuming run checks with this
    before it restores anything (coupling.writers.resumable_checkpoint)."""
    import h5py

    def visit(_name, obj):
        dict(obj.attrs)
        if isinstance(obj, h5py.Dataset):
            obj[()]
    try:
        with h5py.File(path, "r") as f:
            dict(f.attrs)
            f.visititems(visit)
    except (OSError, KeyError, RuntimeError, ValueError, TypeError) as exc:   # h5py's read errors
        return f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else 'unreadable'}"
    return None


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    return atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))
