"""The tasks a batch runs on its workers: one recording, and one fit.

Each task writes its outputs into its own folder under the batch's output (atomically,
:mod:`bayesjump._io`), then a small ``item.json`` / ``fit.json`` last: the record of
its key, status and time. A task never raises for a bad input: the failure and its
one-line reason are the result, so one bad file never stops the rest. A worker that
dies mid-task leaves no record, and the scheduler runs the task again elsewhere; the
outputs of the second run replace those of the first, file by file, so nothing is
duplicated.
"""

from __future__ import annotations

import dataclasses
import json
import os
import socket
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

from bayesjump._io import atomic_write, looks_like_video
from bayesjump.batch.items import BatchOptions
from bayesjump.errors import BayesJumpError, InputError
from bayesjump.manifest import ManifestRow

__all__ = [
    "FIT_RECORD",
    "ITEM_RECORD",
    "classic_config",
    "process_fit",
    "process_item",
    "read_record",
]

ITEM_RECORD = "item.json"
FIT_RECORD = "fit.json"
TRAJECTORY = "trajectory.csv"
JUMPS = "jumps.csv"
OVERLAY = "overlay.mp4"


def _one_line(exc: BaseException) -> str:
    text = str(exc) if isinstance(exc, BayesJumpError) else f"{type(exc).__name__}: {exc}"
    return " ".join(text.split())[:500]


def _where() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def write_record(record: Mapping[str, object], path: Path) -> None:
    with atomic_write(path, "w", encoding="utf-8") as fh:
        fh.write(json.dumps(record, indent=1, default=str) + "\n")


def read_record(path: Path) -> dict | None:
    """A task's record, or None when it is missing or unreadable (the task reruns)."""
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def classic_config(row: ManifestRow, options: BatchOptions):
    """The row's :class:`~bayesjump.classic.ClassicConfig`: options, then the row's own."""
    from bayesjump.classic import ClassicConfig

    over = dict(options.classic)
    over.update(row.classic_overrides())
    return ClassicConfig.protocol(row.protocol or options.protocol, **over)


def _load(row: ManifestRow, options: BatchOptions):
    """The row's trajectory: tracked from its video, or read from its CSV."""
    from bayesjump.trajectory import META_IMAGE_H, META_IMAGE_W, read_trajectory

    path = row.path
    if not path.is_file():
        raise InputError("no such file; check the path", path=path)
    video = looks_like_video(path)
    if video:
        from bayesjump.track import track_video

        traj = track_video(
            path,
            row.tracker or options.tracker,
            dictionary=options.dictionary,
            marker_id=options.marker_id,
            face_model=options.face_model,
        )
    else:
        traj = read_trajectory(path)
    if options.stabilise:
        from bayesjump.track.camera import stabilise

        traj = stabilise(traj)
    if row.image_w_px is not None:
        meta = {**traj.meta, META_IMAGE_W: str(row.image_w_px), META_IMAGE_H: str(row.image_h_px)}
        traj = dataclasses.replace(traj, meta=meta)
    return traj, video


def process_item(row: ManifestRow, key: str, options: BatchOptions, folder: str) -> dict:
    """Track (a video) or read (a CSV), analyse by paper 000's method, write the outputs.

    Writes into ``folder``: ``trajectory.csv``, ``jumps.csv`` (the classic jump table
    with the outlier checks, as ``bayesjump analyze -o`` writes it, plus subject and
    trial), ``overlay.mp4`` for a video (unless ``options.overlay`` is off) and
    ``item.json``. Returns that record: ``status`` "ok" or "failed" with ``reason``.
    """
    from bayesjump.checks import check_rows
    from bayesjump.classic import analyze_trajectory
    from bayesjump.gravity import trial_gravity
    from bayesjump.jumptable import write_jump_table
    from bayesjump.trajectory import META_G, write_trajectory

    out = Path(folder)
    t0 = time.perf_counter()
    record: dict[str, object] = {
        "subject": row.subject,
        "trial": row.trial,
        "path": str(row.path),
        "key": key,
        "worker": _where(),
    }
    try:
        cfg = classic_config(row, options)
        traj, video = _load(row, options)
        g, g_source = trial_gravity(
            options.g,
            options.latitude_deg,
            options.altitude_m,
            header_g=traj.meta.get(META_G),
            row=row,
        )
        results = analyze_trajectory(traj, g=g, config=cfg)
        rows = [
            {"subject": row.subject, "trial": row.trial, **r} for r in check_rows(traj, results)
        ]
        write_trajectory(traj, out / TRAJECTORY)
        write_jump_table(rows, out / JUMPS)
        outputs = [TRAJECTORY, JUMPS]
        if video and options.overlay:
            from bayesjump._io import atomic_path
            from bayesjump.track import overlay_jumps, write_overlay

            with atomic_path(out / OVERLAY) as tmp:
                write_overlay(row.path, traj, tmp, jumps=overlay_jumps(results))
            outputs.append(OVERLAY)
        record.update(
            status="ok",
            g_m_s2=g,
            g_source=g_source,
            n_frames=traj.n_frames,
            n_jumps=len(results),
            n_measured=sum(r.ok for r in results),
            outputs=outputs,
        )
    except Exception as exc:  # one bad recording never stops the batch
        record.update(status="failed", reason=_one_line(exc))
    record["seconds"] = time.perf_counter() - t0
    write_record(record, out / ITEM_RECORD)
    return record


def process_fit(
    name: str,
    members: Sequence[tuple[ManifestRow, str]],
    records: Sequence[Mapping[str, object]],
    key: str,
    options: BatchOptions,
    folder: str,
) -> dict:
    """Fit the model to the recordings of one study (or subject) that were analysed.

    ``members`` are ``(row, recording folder)``; ``records`` their item records (the
    failed ones are left out of the fit). The same code path as ``bayesjump fit``:
    :func:`~bayesjump.bayes.study.prepare_study`, :func:`~bayesjump.bayes.study.fit_study`
    (with its retry), the jump and subject rows and the outlier checks. Writes
    ``jumps.csv``, ``subjects.csv``, ``posterior.nc`` and ``fit.json`` into ``folder``.
    """
    out = Path(folder)
    t0 = time.perf_counter()
    fo = options.fit
    record: dict[str, object] = {"fit": name, "key": key, "worker": _where()}
    try:
        from bayesjump.bayes import InferenceConfig, load_model_spec
        from bayesjump.bayes.study import fit_tables, prepare_study, write_fit_tables
        from bayesjump.trajectory import read_trajectory

        items = []
        for (row, rec_dir), rec in zip(members, records, strict=True):
            if rec.get("status") != "ok":
                continue
            traj = read_trajectory(Path(rec_dir) / TRAJECTORY)
            items.append(
                (row.subject, row.trial, traj, float(rec["g_m_s2"]), classic_config(row, options))
            )
        if not items:
            raise InputError(f"fit {name}: none of its recordings could be analysed")
        spec = load_model_spec(fo.model)
        if fo.body is not None:  # as `bayesjump fit --body`
            from bayesjump.bayes.spec import with_body

            spec = with_body(spec, fo.body)
        prep = prepare_study(items)
        extra = {} if fo.target_accept is None else {"target_accept": fo.target_accept}
        cfg = InferenceConfig(
            num_warmup=fo.draws, num_samples=fo.draws, num_chains=fo.chains, **extra
        )
        res, rows, subjects = fit_tables(
            prep, spec, method=fo.method, seed=fo.seed, ci=fo.ci, config=cfg
        )
        write_fit_tables(res, rows, subjects, out)
        record.update(
            status="ok",
            method=res.method,
            runtime_s=res.runtime_s,
            n_jumps=prep.data.n_jumps,
            warnings=[*prep.warnings, *res.warnings],
        )
    except Exception as exc:
        record.update(status="failed", reason=_one_line(exc))
    record["seconds"] = time.perf_counter() - t0
    write_record(record, out / FIT_RECORD)
    return record
