"""One executor for every parallel job (dataset generation, feature extraction).

A local process pool through joblib (``loky`` backend) by default; a
``dask.distributed`` cluster when the user names a scheduler address
(``tcp://HOST:PORT``), through joblib's dask backend, so the task code is
the same in both.  Results come back as they complete (unordered), so the
caller can record each one at once (a manifest, a progress bar) and a kill
loses only the tasks in flight.

Each task's exception is caught in the worker and returned as a
:class:`TaskFailure`, so one bad task never takes the others down.
"""
from __future__ import annotations

import contextlib
import traceback
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Iterator

from planetvib.errors import ConfigError, PlanetvibError


@dataclass(frozen=True)
class TaskFailure:
    """A task that raised: the exception's one-line message and its traceback."""

    message: str
    traceback: str
    expected: bool  # a PlanetvibError (bad input) rather than a bug


def guarded(fn: Callable, task: Any):
    """``(task, fn(task))``, or ``(task, TaskFailure)`` when it raised: one task as every executor runs it."""
    try:
        return task, fn(task)
    except PlanetvibError as exc:
        return task, TaskFailure(str(exc), traceback.format_exc(), True)
    except Exception as exc:  # noqa: BLE001 - reported per task, never swallowed
        return task, TaskFailure(f"{type(exc).__name__}: {exc}", traceback.format_exc(), False)


@contextlib.contextmanager
def backend(jobs: int, scheduler: str | None):
    """The joblib backend of ``jobs`` local processes, or of a dask cluster at ``scheduler``.

    Yields the keyword arguments of :class:`joblib.Parallel` (``n_jobs``);
    inside the block every ``joblib.Parallel`` that takes them (the
    cross-validation folds of :func:`planetvib.detect.train` and
    :func:`~planetvib.detect.evaluate` with ``n_jobs=``) runs there: on the
    cluster through joblib's dask backend (``n_jobs=-1``: every worker).
    An unreachable scheduler is one ConfigError naming it.
    """
    import joblib
    if scheduler is None:
        yield dict(n_jobs=jobs)
        return
    try:
        from dask.distributed import Client
    except ImportError:
        raise ConfigError("scheduler", scheduler, "dask.distributed installed",
                          "install the extra: pip install 'planetvib[dask]'") from None
    try:
        client = Client(scheduler, timeout="10s")
    except (OSError, TimeoutError) as exc:
        raise ConfigError("scheduler", scheduler, "the address of a running dask scheduler (tcp://HOST:PORT)",
                          f"could not connect: {exc}") from None
    try:
        with joblib.parallel_config(backend="dask"):
            yield dict(n_jobs=-1)
    finally:
        client.close()


def run_tasks(fn: Callable, tasks: Iterable, *, jobs: int = 1, scheduler: str | None = None,
              progress: bool = True, desc: str = "", unit: str = "task",
              total: int | None = None) -> Iterator[tuple[Any, Any]]:
    """Run ``fn(task)`` for every task; yield ``(task, result)`` as each completes.

    Parameters
    ----------
    fn : callable
        A top-level (picklable) function of one argument.
    tasks : iterable
        Listed first, unless ``total`` is given: then taken as the workers
        need them (joblib keeps about two per worker in flight; with workers
        it takes them in its own thread, so the iterable must not change
        what the caller's thread reads meanwhile).
    jobs : int
        Local worker processes (1 runs in this process, no pickling).
    scheduler : str, optional
        A dask.distributed scheduler address; overrides ``jobs``.
    progress : bool
        A tqdm bar with tasks done and the time left.
    total : int, optional
        The number of tasks, for the bar, when ``tasks`` is not to be listed
        first (a generator over a long input).

    Yields
    ------
    (task, result) where result is ``fn(task)`` or a :class:`TaskFailure`.
    """
    if total is None:
        tasks = list(tasks)
        total = len(tasks)
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ConfigError("jobs", jobs, "an integer >= 1")
    bar = None
    if progress and total:
        from tqdm.auto import tqdm
        bar = tqdm(total=total, desc=desc, unit=unit, smoothing=0.1)
    try:
        if jobs == 1 and scheduler is None:
            for t in tasks:
                out = guarded(fn, t)
                if bar is not None:
                    bar.update(1)
                yield out
            return
        import joblib
        with backend(jobs, scheduler) as kw:
            par = joblib.Parallel(return_as="generator_unordered", **kw)
            for out in par(joblib.delayed(guarded)(fn, t) for t in tasks):
                if bar is not None:
                    bar.update(1)
                yield out
    finally:
        if bar is not None:
            bar.close()


def say_estimate(head: str, n_tasks: int, seconds_each: float, *, workers: int | None, basis: str) -> None:
    """One line on stderr before a long parallel job: ``head``, then about how long ``n_tasks`` tasks of
    ``seconds_each`` take on ``workers`` local workers (None: a cluster, whose share this cannot know),
    and ``basis``, what the time per task was measured on."""
    import sys

    if workers is None:
        print(f"{head}, about {seconds_each:.1f} s each in one worker ({basis}); the cluster's share depends on its "
              "workers", file=sys.stderr)
        return
    total = seconds_each * n_tasks / workers
    when = f"{total / 60:.0f} min" if total >= 90 else f"{total:.0f} s"
    print(f"{head}, about {when} with {workers} worker{'s' if workers > 1 else ''} ({basis})", file=sys.stderr)
