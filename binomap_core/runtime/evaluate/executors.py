"""Where trials run: this machine's process pool (``local``) or a Ray cluster (``ray``).

Both take top-level functions of one picklable argument and yield results as trials finish, in any
order; a trial's result depends only on its task, so the executor and the number of workers change
only the wall time. Each worker process keeps its own PyBullet clients and IK between trials (see
:func:`~binomap_core.runtime.benchmark.series.runner_for`); every trial still builds a fresh World.
"""

from __future__ import annotations

import multiprocessing
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator, Sequence
from typing import Any, TypeVar

from binomap_core.errors import BinomapError, ConfigError

T = TypeVar("T")
R = TypeVar("R")

EXECUTORS = ("local", "ray")


class Executor(ABC):
    """Runs ``fn`` on every item, yielding results as they finish."""

    name: str = ""

    @abstractmethod
    def map_unordered(self, fn: Callable[[T], R], items: Sequence[T]) -> Iterator[R]:
        """``fn(item)`` for every item, in completion order."""

    def close(self) -> None:  # noqa: B027 (nothing to free by default)
        """Free the workers."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class LocalExecutor(Executor):
    """``workers`` spawned processes on this machine (1: in this process)."""

    name = "local"

    def __init__(self, workers: int = 1) -> None:
        if workers < 1:
            raise ConfigError("--workers must be at least 1", field="--workers")
        self.workers = workers

    def map_unordered(self, fn: Callable[[T], R], items: Sequence[T]) -> Iterator[R]:
        """Run in this process with one worker, else in a pool of spawned processes."""
        if self.workers == 1 or len(items) <= 1:
            for item in items:
                yield fn(item)
            return
        context = multiprocessing.get_context("spawn")
        with context.Pool(min(self.workers, len(items))) as pool:
            yield from pool.imap_unordered(fn, items, chunksize=1)


class RayExecutor(Executor):
    """Ray tasks on the cluster at ``address`` (``None``: a local Ray instance started here, with
    ``workers`` CPUs, or all of them). One task per trial, at most ``workers`` in flight when given;
    Ray reuses its worker processes, so each keeps its PyBullet clients between trials.

    Raises:
        BinomapError: Ray is not installed (``pip install 'binomap[ray]'``) or the cluster is unreachable.
    """

    name = "ray"

    def __init__(self, address: str | None = None, workers: int | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise BinomapError("the ray executor needs Ray: pip install 'binomap[ray]'") from None
        if workers is not None and workers < 1:
            raise ConfigError("--workers must be at least 1", field="--workers")
        self._ray: Any = ray
        self._started = not ray.is_initialized()
        if self._started:
            kwargs: dict[str, Any] = {
                "include_dashboard": False,
                "log_to_driver": False,
                "configure_logging": False,
            }
            if address is None:
                kwargs["num_cpus"] = workers
            try:
                ray.init(address=address, **kwargs)
            except (ConnectionError, RuntimeError) as exc:
                raise BinomapError(f"cannot reach the Ray cluster at {address or 'local'}: {exc}") from None
        self.workers = workers

    def map_unordered(self, fn: Callable[[T], R], items: Sequence[T]) -> Iterator[R]:
        """Submit ``fn`` as a Ray task per item (``workers`` at a time) and yield results as they come."""
        ray = self._ray
        remote = ray.remote(num_cpus=1)(fn)
        limit = self.workers or len(items)
        queue = list(items)[::-1]
        pending: list[Any] = []
        while queue or pending:
            while queue and len(pending) < limit:
                pending.append(remote.remote(queue.pop()))
            done, pending = ray.wait(pending, num_returns=1)
            yield ray.get(done[0])

    def close(self) -> None:
        """Shut down the Ray instance this executor started (a cluster it joined stays up)."""
        if self._started and self._ray.is_initialized():
            self._ray.shutdown()


def make_executor(name: str, workers: int = 1, address: str | None = None) -> Executor:
    """The executor ``name`` (:data:`EXECUTORS`).

    Raises:
        ConfigError: an unknown executor, ``--address`` without ``ray``, or ``workers`` < 1.
    """
    if name == "local":
        if address is not None:
            raise ConfigError("--address applies to --executor ray only", field="--address")
        return LocalExecutor(workers)
    if name == "ray":
        return RayExecutor(address, workers)
    raise ConfigError(f"unknown executor '{name}'", field="--executor", choices=EXECUTORS, value=name)
