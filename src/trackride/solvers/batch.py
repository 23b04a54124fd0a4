"""Many runs at once: the path of sweeps.

:func:`simulate_many` validates every case first (the errors of bad cases are returned
in their place, before anything runs), then runs the lumped models on the compiled
engine in parallel batches of one shape (Numba ``prange`` over the machine's cores),
and the others (SciPy engine, multibody) one by one. A case that fails at run time
returns its typed error, carrying its partial result; the other cases complete.
"""

from __future__ import annotations

import warnings

from ..errors import ParameterError

__all__ = ["simulate_many"]


def simulate_many(cases, *, chunk=256):
    """Run many cases; ``cases`` is a sequence of dicts of :func:`trackride.simulate`'s arguments
    (``plant`` and ``terrain`` among them). Returns one Result or TrackrideError per case, in order.

    A case with ``check_convergence`` true is run again at a 100 times tighter tolerance, in a
    second batch of its own, and its summary gets ``numerical_change`` as in :func:`trackride.simulate`.

    Runs of the compiled engine go in parallel batches of up to ``chunk`` cases. The warnings
    each case raised are kept on its Result or error as ``warnings`` (a list of messages), not
    issued. Any exception one case raises (an input error, or a bug) is returned in its place;
    the other cases run.
    """
    from ..options import RUN_OPTIONS, check_option
    from .fast import integrate_batch
    from .simulate import _run, prepare, run_result, run_setup

    out = [None] * len(cases)
    batches = {}
    notes = [[] for _ in cases]
    checked = []
    for i, case in enumerate(cases):
        args = dict(case)
        try:
            flag = args.pop("check_convergence", False)
            if check_option(RUN_OPTIONS["check_convergence"], False if flag is None else flag):
                checked.append(i)
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                job = prepare(args.pop("plant"), args.pop("terrain"), **args)
            notes[i] += [str(w.message) for w in caught]
        except KeyError as exc:
            out[i] = ParameterError(f"case {i}: missing {exc.args[0]!r}", key=exc.args[0], value=None)
            continue
        except Exception as exc:  # noqa: BLE001 - one case's error is its own result
            out[i] = exc
            continue
        if callable(job):
            out[i] = job
        elif job[5] == "fast":
            mdl = job[0]
            batches.setdefault((mdl.n_stations, mdl.nh, job[7]), []).append((i, job))
        else:
            out[i] = job
    for (_, _, rtol), jobs in batches.items():
        for start in range(0, len(jobs), chunk):
            part = jobs[start:start + chunk]
            # the same setup and Result as a single run (simulate._run), the integration batched
            setups = [run_setup(mdl, T, z0, hz, engine, method, tol, inputs, stamp)
                      for _, (mdl, T, W, z0, hz, engine, method, tol, _atol, _max, inputs, stamp) in part]
            runs = integrate_batch([j[0] for _, j in part], [(j[1], j[2], U) for (_, j), (U, _, _) in zip(part, setups)],
                                   [j[3] for _, j in part], [t for _, t, _ in setups], rtol)
            for (i, job), (U, t, inputs), integrated in zip(part, setups, runs):
                try:
                    with warnings.catch_warnings(record=True) as caught:
                        warnings.simplefilter("always")
                        result, err = run_result(job[0], t, job[1], job[2], U, inputs, integrated)
                    notes[i] += [str(w.message) for w in caught]
                except Exception as exc:  # noqa: BLE001 - one case's error is its own result
                    out[i] = exc
                    continue
                out[i] = result if err is None else err
    for i, item in enumerate(out):
        if callable(item) or isinstance(item, tuple):
            try:
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always")
                    out[i] = item() if callable(item) else _run(*item)
            except Exception as exc:  # noqa: BLE001 - one case's error is its own result
                out[i] = exc
            notes[i] += [str(w.message) for w in caught]
    _check_convergence(cases, out, notes, [i for i in checked if not isinstance(out[i], Exception)], chunk)
    for item, note in zip(out, notes):
        try:
            item.warnings = note
        except AttributeError:  # an exception type that takes no attributes
            pass
    return out


def _check_convergence(cases, out, notes, which, chunk):
    """Rerun the cases ``which`` at a 100 times tighter tolerance (one more batch) and attach the change."""
    from .simulate import attach_numerical_change, tighter

    if not which:
        return
    tight_cases = []
    for i in which:
        case = {k: v for k, v in cases[i].items() if k != "check_convergence"}
        tight_cases.append({**case, **tighter(out[i])})
    for i, tight in zip(which, simulate_many(tight_cases, chunk=chunk)):
        if isinstance(tight, Exception):
            notes[i].append(f"numerical check: the run at the tighter tolerance failed: {tight}")
            continue
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            attach_numerical_change(out[i], tight)
        notes[i] += [str(w.message) for w in caught]
