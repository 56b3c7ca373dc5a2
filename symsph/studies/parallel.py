"""Independent blocks of work in worker processes: bounded, cancellable, deterministic.

``run_blocks(function, blocks, jobs)`` calls ``function(*block)`` for every block and
returns the results in the order of ``blocks`` (so outputs never depend on scheduling).
Workers are capped at the number of blocks and of cores; Ctrl-C cancels every pending
block and stops the workers at once.  ``cost`` (optional) orders the submission, most
expensive first, which keeps both cores busy to the end.

``scheduler`` runs the blocks on a Dask distributed cluster instead (the optional
dependency ``symsph[distributed]``): ``"local"`` starts a ``LocalCluster`` of ``jobs``
single-threaded worker processes for the call, any other value is a scheduler's address
(``tcp://host:8786``).  Each block runs with the caller's disk-cache settings, so workers
share the content-keyed cache through a folder they can all reach (``--cache-dir``).  On
an interrupt the pending blocks are cancelled; on a remote cluster a block already running
finishes on its worker (its result is dropped).
"""

from __future__ import annotations

import logging
import os
import signal
import uuid
from pathlib import Path
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

from ..core import cache
from ..core.errors import ResourceError
from ..core.validate import worker_count

__all__ = ["run_blocks"]


def _init_worker(cache_dir, use_cache):
    # the parent handles Ctrl-C and stops the workers; a worker ignores SIGINT so that it
    # neither prints a traceback nor keeps going on its own
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if cache_dir:
        cache.set_cache_dir(cache_dir)
    cache.set_enabled(use_cache)


def _remote(function, block, cache_dir, use_cache, max_mb):
    """One block on a Dask worker, with the caller's cache settings (a long-lived worker
    keeps nothing from an earlier run: ``None`` restores the default folder)."""
    cache.set_cache_dir(cache_dir)
    cache.set_enabled(use_cache)
    if max_mb is not None:
        os.environ["SYMSPH_CACHE_MAX_MB"] = max_mb
    return function(*block)


def _dask_client(scheduler, workers):
    """``(client, cluster or None)`` for ``scheduler`` (``"local"`` or an address)."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise ResourceError(
            "a Dask scheduler needs the optional dependency: pip install 'symsph[distributed]'"
        ) from None
    if scheduler == "local":
        cluster = LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=logging.ERROR
        )
        return Client(cluster), cluster
    try:
        return Client(scheduler, timeout="5s"), None
    except (OSError, TimeoutError, ValueError) as exc:
        raise ResourceError(f"cannot reach the Dask scheduler {scheduler!r}: {str(exc).splitlines()[0]}") from None


def _run_dask(function, blocks, scheduler, workers, progress, order, label):
    folder = cache._settings["dir"] or os.environ.get("SYMSPH_CACHE_DIR")
    # an absolute path: a remote worker resolves a relative one in its own working folder
    settings = (str(Path(folder).resolve()) if folder else None, cache.enabled(), os.environ.get("SYMSPH_CACHE_MAX_MB"))
    client, cluster = _dask_client(scheduler, workers)
    from dask.distributed import as_completed

    results = [None] * len(blocks)
    futures = []
    try:
        # pure=False: a block is run once per call, never served from Dask's own memo
        run = uuid.uuid4().hex
        # most expensive first, as in the local pool: Dask runs higher priorities first
        futures = [
            client.submit(
                _remote, function, blocks[i], *settings, pure=False, key=f"symsph-{run}-{i}", priority=len(order) - rank
            )
            for rank, i in enumerate(order)
        ]
        index = {f.key: i for f, i in zip(futures, order)}
        for done_count, fut in enumerate(as_completed(futures), 1):
            i = index[fut.key]
            results[i] = fut.result()
            if progress:
                progress(f"[{done_count}/{len(blocks)}] {label(blocks[i])}")
    except BaseException:
        client.cancel(futures)
        raise
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return results


def run_blocks(function, blocks, jobs=1, progress=None, cost=None, label=str, scheduler=None):
    """``[function(*block) for block in blocks]``, in worker processes when ``jobs > 1``, or
    on a Dask cluster when ``scheduler`` is given."""
    blocks = list(blocks)
    if scheduler is not None and blocks:
        order = sorted(range(len(blocks)), key=lambda i: -cost(blocks[i])) if cost else range(len(blocks))
        workers = worker_count(jobs, max(len(blocks), 1)) if scheduler == "local" else jobs
        return _run_dask(function, blocks, scheduler, workers, progress, list(order), label)
    workers = worker_count(jobs, max(len(blocks), 1))
    results = [None] * len(blocks)
    if workers <= 1 or len(blocks) <= 1:
        for i, block in enumerate(blocks):
            results[i] = function(*block)
            if progress:
                progress(f"[{i + 1}/{len(blocks)}] {label(block)}")
        return results
    order = sorted(range(len(blocks)), key=lambda i: -cost(blocks[i])) if cost else range(len(blocks))
    settings = (cache._settings["dir"] or os.environ.get("SYMSPH_CACHE_DIR"), cache.enabled())
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_init_worker, initargs=settings)
    processes = []
    try:
        futures = {pool.submit(function, *blocks[i]): i for i in order}
        processes = list((getattr(pool, "_processes", None) or {}).values())
        pending, done_count = set(futures), 0
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                i = futures[fut]
                results[i] = fut.result()
                done_count += 1
                if progress:
                    progress(f"[{done_count}/{len(blocks)}] {label(blocks[i])}")
    except BaseException:
        processes = processes or list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in processes:
            proc.terminate()
        raise
    pool.shutdown(wait=True)
    return results
