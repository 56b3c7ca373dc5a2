"""Independent blocks of work in worker processes: bounded, cancellable, deterministic.

``run_blocks(function, blocks, jobs)`` calls ``function(*block)`` for every block and
returns the results in the order of ``blocks`` (so outputs never depend on scheduling).
Workers are capped at the number of blocks and of cores; Ctrl-C cancels every pending
block and stops the workers at once.  ``cost`` (optional) orders the submission, most
expensive first, which keeps both cores busy to the end.
"""

from __future__ import annotations

import os
import signal
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

from ..core import cache
from ..core.validate import worker_count

__all__ = ["run_blocks"]


def _init_worker(cache_dir, use_cache):
    # the parent handles Ctrl-C and stops the workers; a worker ignores SIGINT so that it
    # neither prints a traceback nor keeps going on its own
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if cache_dir:
        cache.set_cache_dir(cache_dir)
    cache.set_enabled(use_cache)


def run_blocks(function, blocks, jobs=1, progress=None, cost=None, label=str):
    """``[function(*block) for block in blocks]``, in worker processes when ``jobs > 1``."""
    blocks = list(blocks)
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
