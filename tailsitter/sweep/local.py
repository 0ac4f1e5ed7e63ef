"""The local backend: chunks flown in this process (``workers = 1``) or on a pool of worker
processes (``workers > 1``), each chunk one :func:`~tailsitter.sweep.work.run_chunk`, a
batch on ``threads`` stepping threads.

Two ways to use two cores, both offered: the batch's threads (the compiled hover loop steps
its copies without the GIL; other flights step only their physics in parallel, their Python
policies one after the other) or processes (everything in parallel, each worker paying its
imports and the compiled callback's load once, about 3 s). Measured on this 2-core machine,
8 fig4_hover copies of 10 s: 0.44 s on one thread, 0.28 s on two; the built-in
hover_robustness (200 runs of 45 s): 53 s on one thread, 28 s on two threads in one process,
about 27 s on two processes. Workers are
started with ``spawn``: a fresh interpreter, no threads or MuJoCo callbacks inherited.

Workers ignore Ctrl-C: the sweep's process takes it, stops handing out chunks and ends its
workers (the runs they were flying are flown again by ``--resume``). A worker that dies (the
interpreter itself killed, which no Python exception does) breaks the pool: the runs not yet
flown are counted as lost, never made up as rows, and ``--resume`` flies them.
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import signal
from collections.abc import Callable, Sequence
from concurrent.futures.process import BrokenProcessPool

from tailsitter.scenario import Scenario
from tailsitter.sweep.sampling import Job
from tailsitter.sweep.work import Outcome, chunked, run_chunk


def _ignore_interrupts() -> None:
    """A worker's initializer: Ctrl-C reaches the whole terminal's process group; the sweep's
    process handles it for all of them."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class LocalBackend:
    """Chunks on this machine: in this process, or on ``workers`` processes; each chunk a
    batch stepped on ``threads`` threads."""

    name = "local"

    def __init__(self, workers: int = 1, threads: int = 1):
        if workers < 1 or threads < 1:
            raise ValueError(f"workers and threads must be >= 1, got {workers} and {threads}")
        self.workers = workers
        self.threads = threads

    def __enter__(self) -> LocalBackend:
        return self

    def __exit__(self, *exc: object) -> None:
        pass

    def execute(self, base: Scenario, jobs: Sequence[Job], deliver: Callable[[list[Outcome]], None]) -> int:
        chunks = chunked(jobs, self.workers)
        if self.workers == 1 or len(chunks) <= 1:
            for chunk in chunks:
                deliver(run_chunk(base, chunk, self.threads))
            return 0
        return self._pool(base, chunks, deliver)

    def _pool(
        self, base: Scenario, chunks: Sequence[Sequence[Job]], deliver: Callable[[list[Outcome]], None]
    ) -> int:
        workers = min(self.workers, len(chunks))
        pool = concurrent.futures.ProcessPoolExecutor(
            max_workers=workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_ignore_interrupts,
        )
        lost = 0
        try:
            futures = {
                pool.submit(run_chunk, base, list(chunk), self.threads): len(chunk) for chunk in chunks
            }
            for future in concurrent.futures.as_completed(futures):
                try:
                    outcomes = future.result()
                except BrokenProcessPool:  # a worker died: these runs are missing, not invented
                    lost += futures[future]
                    continue
                deliver(outcomes)
        except BaseException:
            _stop(pool)
            raise
        pool.shutdown(wait=True)
        return lost


def _stop(pool: concurrent.futures.ProcessPoolExecutor) -> None:
    """End the pool now: queued chunks cancelled, running ones' workers terminated (the pool
    would otherwise finish them before the interpreter exits)."""
    terminate = getattr(pool, "terminate_workers", None)  # Python >= 3.14
    if terminate is not None:
        terminate()
    else:
        for process in list(getattr(pool, "_processes", {}).values()):
            if process.is_alive():
                process.terminate()
    pool.shutdown(wait=True, cancel_futures=True)
