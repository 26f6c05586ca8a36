"""Model evaluations for calibrate and diagnose: many short simulations, each reduced to a small
summary where it ran, on workers that live as long as the fit.

A fit evaluates the model at many nearby points (parameter overrides and effects) over the same
conditions and terrain seeds.  :class:`ModelPool` keeps its worker processes for its whole life
(a spawned worker pays its imports and the kernel's cache load once, not per batch) and runs
each task's ``summarise(result)`` in the worker, so a few kB travel back instead of the
simulation's ~13 MB record.  Local workers are ``spawn``-started processes (safe on Windows);
with ``scheduler`` (an address such as ``tcp://host:8786`` or a ``distributed.Client``) the tasks
go to that Dask cluster, whose workers need drillrig installed.  ``workers=0`` or ``1`` runs
in this process.

A simulation that fails (:class:`~drillrig.simulation.SimulationError`, e.g. "ru_link_3 left its
range") is not an exception here: its slot holds a :class:`Failure` with the message, so the
caller can say which candidate and which parameter value failed.
"""
from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from typing import Any

from drillrig.utils.errors import DrillrigError

Effects = tuple[tuple[str, tuple[tuple[str, float], ...]], ...]


@dataclass(frozen=True)
class ModelPoint:
    """One model: parameter-set overrides ``{dotted key: value}`` and effects ``[(name, {param: value})]``.

    Hashable (sorted tuples), so evaluations can be cached by point."""

    overrides: tuple[tuple[str, float], ...] = ()
    effects: Effects = ()

    @classmethod
    def make(cls, overrides: Mapping[str, float] | None = None,
             effects: Sequence[tuple[str, Mapping[str, float]]] = ()) -> ModelPoint:
        return cls(tuple(sorted((k, float(v)) for k, v in (overrides or {}).items())),
                   tuple((n, tuple(sorted((k, float(v)) for k, v in dict(p).items()))) for n, p in effects))

    def effect_list(self) -> list[tuple[str, dict]]:
        return [(n, dict(p)) for n, p in self.effects]

    def with_effects(self, effects: Sequence[tuple[str, Mapping[str, float]]]) -> ModelPoint:
        return ModelPoint.make(dict(self.overrides), self.effect_list() + [(n, dict(p)) for n, p in effects])


@dataclass(frozen=True)
class Failure:
    """A simulation that did not finish: its conditions' label and the simulator's message."""

    label: str
    message: str

    def __str__(self) -> str:
        return self.message


@dataclass(frozen=True)
class Task:
    conditions: Any                       # drillrig.simulation.Conditions
    point: ModelPoint
    summarise: Callable[[Any], Any]       # SimulationResult -> small summary (picklable)
    parameter_set: Any = None             # Parameters, a path, or None (the default set)


def run_task(task: Task):
    """Simulate one task and summarise it (runs in the worker)."""
    from drillrig.simulation import SimulationError, simulate

    try:
        res = simulate(task.conditions, params=task.parameter_set, overrides=dict(task.point.overrides),
                       effects=task.point.effect_list())
    except SimulationError as e:
        return Failure(task.conditions.label(), str(e))
    return task.summarise(res)


@dataclass
class ModelPool:
    """Runs :class:`Task` lists on local processes or a Dask cluster; use as a context manager.

    ``workers``: local processes (default: all cores; 0 or 1: in this process).
    ``scheduler``: a Dask scheduler address or ``distributed.Client`` (then ``workers`` is ignored).
    ``progress``: draw a bar per batch (``None``: only on a terminal, ``False``: never)."""

    workers: int | None = None
    scheduler: Any = None
    progress: bool | None = None
    n_simulations: int = 0
    n_failed: int = 0
    _executor: Any = field(default=None, repr=False)
    _client: Any = field(default=None, repr=False)
    _own_client: bool = field(default=False, repr=False)

    def __enter__(self) -> ModelPool:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def n_workers(self) -> int:
        if self.scheduler is not None:
            client = self._dask()
            return max(1, len(client.scheduler_info().get("workers", {})))
        return max(1, self.workers if self.workers is not None else (os.cpu_count() or 1))

    def _dask(self):
        if self._client is None:
            try:
                from distributed import Client
            except ImportError:  # pragma: no cover - dask is a dependency, but keep the message clear
                raise DrillrigError("--scheduler needs dask.distributed (pip install 'dask[distributed]')") from None
            if isinstance(self.scheduler, Client):
                self._client = self.scheduler
            else:
                try:
                    self._client = Client(self.scheduler, timeout="20s")
                except (OSError, TimeoutError) as e:
                    raise DrillrigError(f"cannot reach the Dask scheduler {self.scheduler!r}: {e}") from None
                self._own_client = True
        return self._client

    def map(self, tasks: Sequence[Task], desc: str = "simulations") -> list:
        """Each task's summary (or :class:`Failure`), in task order."""
        from drillrig.utils.progress import progress

        tasks = list(tasks)
        out: list = [None] * len(tasks)
        bar = progress(total=len(tasks), desc=desc, unit="sim", quiet=self.progress is False, leave=False)
        try:
            if not tasks:
                pass
            elif self.scheduler is not None:
                from distributed import as_completed as dask_completed

                client = self._dask()
                futures = client.map(run_task, tasks, pure=False)
                index = {f.key: i for i, f in enumerate(futures)}
                for fut in dask_completed(futures):
                    out[index[fut.key]] = fut.result()
                    bar.update()
            elif self.n_workers <= 1 or len(tasks) == 1:
                for i, t in enumerate(tasks):
                    out[i] = run_task(t)
                    bar.update()
            else:
                if self._executor is None:
                    import multiprocessing as mp

                    self._executor = ProcessPoolExecutor(self.n_workers, mp_context=mp.get_context("spawn"))
                futures = {self._executor.submit(run_task, t): i for i, t in enumerate(tasks)}
                for fut in as_completed(futures):
                    out[futures[fut]] = fut.result()
                    bar.update()
        finally:
            bar.close()
        self.n_simulations += len(tasks)
        self.n_failed += sum(isinstance(o, Failure) for o in out)
        return out

    def close(self) -> None:
        if self._executor is not None:
            self._executor.shutdown(wait=True, cancel_futures=True)
            self._executor = None
        if self._client is not None and self._own_client:
            self._client.close()
        self._client = None
