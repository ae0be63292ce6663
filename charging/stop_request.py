"""A request to stop a long run cleanly at its next checkpoint: SIGTERM, or a first Ctrl-C.

A batch scheduler (SLURM, PBS, Kubernetes) sends SIGTERM some time before it kills a job at its
wall-time limit, and a user stops a run with Ctrl-C.  Without this, either of them loses what was
simulated since the last periodic checkpoint (up to `checkpoint_every_min`).  With it, the first
signal only sets a flag; the run's loops look at the flag where they can checkpoint (a DEM dump
between two chunks, the cycle after each dump, a delivery scene between two calls of the chute
driver: seconds of wall time apart) and stop there as at the `--max-wall-min` limit (exit
status 4, continued with `--resume`).  A second signal stops at once: Ctrl-C raises
KeyboardInterrupt, SIGTERM exits with status 143, and the run resumes from the last checkpoint
written.

Only the CLI installs the handlers (`on_signals`), and only around runs whose loops look at the
flag; anything else keeps Python's own handling.
"""

from __future__ import annotations

import contextlib
import signal
import sys

_state = {"reason": None}


def request(reason: str = "a stop request") -> None:
    """Ask the running loop to stop at its next checkpoint."""
    _state["reason"] = reason


def requested() -> bool:
    return _state["reason"] is not None


def reason() -> str | None:
    """What asked for the stop ("SIGTERM", "Ctrl-C", ...), or None."""
    return _state["reason"]


def clear() -> None:
    _state["reason"] = None


def _handler(signum, frame):
    name = "Ctrl-C" if signum == signal.SIGINT else signal.Signals(signum).name
    if requested():                      # the second signal: stop now
        if signum == signal.SIGINT:
            raise KeyboardInterrupt
        raise SystemExit(128 + signum)
    request(name)
    again = "Ctrl-C again" if signum == signal.SIGINT else "it again"
    print(f"\nbfsim: {name}: stopping at the next checkpoint (seconds); send {again} to stop at once",
          file=sys.stderr, flush=True)


@contextlib.contextmanager
def on_signals(signals=(signal.SIGTERM, signal.SIGINT)):
    """Within the block, the first of `signals` requests a stop and the second stops at once;
    the previous handlers and a clear flag come back after it."""
    clear()
    old = {s: signal.signal(s, _handler) for s in signals}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        clear()
