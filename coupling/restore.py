"""A run's state read back from its checkpoints: what `bfsim run --resume` restores, and what
`bfsim scatter`, a run from another run's bed (`coupling.from_run`) and the analysis scripts in
docs/ read a finished run with.

The case a checkpoint is read under is the case the run was made with: its text, with every key
whose default has changed since pinned to the value the checkpoint's record gives (`case_as_run`).
"""

from __future__ import annotations

from pathlib import Path

from cases import loads_case


class RestoreError(Exception):
    """A checkpoint that cannot be restored (a user error: exit status 2)."""


def restored_state(model, out: Path, cp: Path):
    """The RunState of checkpoint ``cp`` of the run in ``out``, with the model's charger (the
    DEM's parcels, frozen and banked) restored to it."""
    from . import h5io
    from .simulation import RunState
    from .writers import checkpoint_history, dem_state_path

    d = h5io.read_checkpoint(cp)["state"]
    if "dump_records" not in d:       # the checkpoint holds only its new records
        try:
            d["dump_records"], d["cycle_records"] = checkpoint_history(out, int(d["dumps_done"]))
        except ValueError as exc:
            raise RestoreError(f"{out}: cannot resume from {cp.name}: {exc}; use --force to start over") from None
    state = RunState.from_dict(model, d)
    restore = getattr(model.charger, "restore", None)
    if restore is not None and state.charger_state:
        restore(dem_state_path(out, state.dumps_done), state.charger_state)
    return state


def restored_run(out: Path, cp: Path | None = None):
    """(model, state) of checkpoint ``cp`` (default: the latest) of the run in ``out``: the
    model built from the case the run was made with, the state as `--resume` restores it.

    The case is the checkpoint's text with every key whose value today's reading of that
    text would change pinned to the value the checkpoint's record gives (`case_resolved`),
    so an analysis of an old run sees the run's settings, not a default changed since; a
    checkpoint without the record is read from its text."""
    from .model import build_model
    from .writers import latest_checkpoint

    cp = latest_checkpoint(out) if cp is None else cp
    model = build_model(loads_case(case_as_run(cp), str(cp)))
    return model, restored_state(model, out, cp)


def case_as_run(cp: Path) -> str:
    """Case text of checkpoint ``cp`` with the recorded values of any changed default
    written in (the pinning the changed-default refusal of `--resume` asks a user to do)."""
    import json
    from cases.loader import changed_keys, flat_keys, resolved_json
    from .tradeoff import with_keys
    text, recorded = recorded_case(cp)
    if recorded is None:
        return text
    ran = flat_keys(recorded)
    changed = changed_keys(ran, flat_keys(resolved_json(loads_case(text, str(cp)))))
    if not changed:
        return text
    return with_keys(text, str(cp), {k: json.loads(ran[k]) if k in ran else None for k in changed})


def recorded_case(cp: Path) -> tuple[str, str | None]:
    """(case text, resolved-case JSON or None) that checkpoint ``cp`` holds; None for a
    checkpoint written before the record existed."""
    import h5py
    with h5py.File(cp, "r") as f:
        recorded = f.attrs.get("case_resolved")
        return str(f.attrs["case_text"]), None if recorded is None else str(recorded)
