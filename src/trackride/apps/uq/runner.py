"""Run an uncertainty study on Dask, resumable, and write its results (docs/uq.md).

The samples of the study's design (:func:`trackride.apps.uq.methods.design`) run in chunks,
one Dask task each, through the sweep's runner and journal
(:func:`trackride.apps.sweep._run_cases`): each arriving row is appended to
``DIR/rows.jsonl`` at once, so a killed study resumes where it stopped, loses no finished
sample and runs none twice. A sample's id is a hash of the whole study (plant, factors,
outputs, method, seed) and its index, so a changed study never takes rows of another.
The results (``DIR/results/``) are written together and atomically
(:func:`trackride.io.replace_folder`).
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import time
from pathlib import Path

import numpy as np

from ...errors import ParameterError

__all__ = ["run_uq", "run_samples", "study_digest", "RESULTS", "JOURNAL"]

RESULTS = "results"
JOURNAL = "rows.jsonl"
_TABLES = ("samples.csv", "samples.parquet")


def study_digest(study) -> str:
    """A hash of everything that decides a study's samples and their outputs (not its worker count or name)."""
    key = {k: v for k, v in study.items() if k not in ("workers", "name")}
    return hashlib.sha1(json.dumps(key, sort_keys=True, default=str).encode()).hexdigest()[:12]


def run_samples(study, evaluate, chunk, **_):
    """The rows of a chunk of samples (on a worker): ``evaluate(study, chunk)``, or an "error" row each if it raised."""
    try:
        return evaluate(study, chunk)
    except Exception as exc:  # noqa: BLE001 - a bug in one chunk: error rows, retried on resume
        return [_error_row(s, exc) for s in chunk]


def _error_row(sample, exc):
    lines = str(exc).strip().splitlines()
    return {"case_id": sample["case_id"], "index": sample["index"], **{f"x.{k}": v for k, v in sample["values"].items()},
            "status": "error", "message": f"{type(exc).__name__}: {lines[0] if lines else ''}"}


def run_uq(study, out_dir, *, evaluate=None, scheduler=None, n_workers=None, chunk_size=None, progress=True,
           figures=True, report=True):
    """Run ``study`` (:func:`~trackride.apps.uq.study.load_uq_study`'s dict, or a study file path) into ``out_dir``.

    ``evaluate(study, samples) -> rows`` computes the outputs of a chunk of samples (default
    the real plant, :func:`trackride.apps.uq.plant.evaluate_samples`); ``scheduler`` a
    running ``dask.distributed`` scheduler's address, else a local cluster of ``n_workers``
    (default the study's ``workers``). Returns the summary (also ``results/summary.json``).
    """
    from ..sweep import CONNECT_TIMEOUT_S, WORKER_TIMEOUT_S, _check_chunk_size, _check_workers, _read_journal, _retry, \
        _run_cases, _warm_compiled
    from ...io import check_output_dir
    from .methods import design
    from .plant import evaluate_samples
    from .study import load_uq_study

    if isinstance(study, (str, Path)):
        study = load_uq_study(study)
    n_workers = _check_workers(study["workers"] if n_workers is None else n_workers)
    _check_chunk_size(chunk_size)
    if scheduler is not None and (not isinstance(scheduler, str) or not scheduler.strip()):
        raise ParameterError(f"scheduler = {scheduler!r}: must be an address such as 'tcp://host:8786'")
    out = check_output_dir(out_dir)
    t0 = time.perf_counter()
    plan = design(study)
    digest = study_digest(study)
    names = [f["name"] for f in study["factors"]]
    samples = [{"case_id": f"{digest}-{i:07d}", "index": i, "values": dict(zip(names, map(float, row)))}
               for i, row in enumerate(plan["values"])]
    out.mkdir(parents=True, exist_ok=True)
    journal = out / JOURNAL
    known = {s["case_id"] for s in samples}
    rows = {k: v for k, v in _read_journal(journal).items() if k in known}
    todo = [s for s in samples if s["case_id"] not in rows or _retry(rows[s["case_id"]], None)]
    todo_ids = {s["case_id"] for s in todo}
    done = {s["case_id"] for s in samples if s["case_id"] in rows and s["case_id"] not in todo_ids}
    resumed = len(done)
    if todo:
        if evaluate is None and scheduler is None:
            _warm_compiled()
        task = functools.partial(run_samples, study, evaluate or evaluate_samples)
        _run_cases(todo, journal, rows, done, len(samples), scheduler, n_workers, chunk_size, CONNECT_TIMEOUT_S,
                   WORKER_TIMEOUT_S, progress, None, None, task=task, lost_row=_error_row, desc="uq")
    wall_s = time.perf_counter() - t0
    ordered = [rows[s["case_id"]] for s in samples if s["case_id"] in rows]
    from .results import write_results

    return write_results(study, plan, ordered, out / RESULTS, wall_s=wall_s, resumed=resumed, figures=figures,
                         report=report)
