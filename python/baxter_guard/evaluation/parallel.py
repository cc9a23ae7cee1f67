"""Independent jobs (scenes to simulate, closed-loop scenarios) in worker processes, one per
core, with their progress reported back to this process through a queue."""

from __future__ import annotations

import os
import queue
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import Manager
from typing import Any


def run_parallel(
    jobs: dict[str, tuple[Callable, tuple]],
    on_update: Callable[[str, str, Any], None] | None = None,
    workers: int | None = None,
) -> dict[str, Any]:
    """Run `fn(*args, updates)` for each job name in worker processes; a worker reports with
    `updates.put((name, kind, value))` and `on_update(name, kind, value)` sees it here. Returns
    each job's result by name; a worker's exception is re-raised here."""
    workers = workers or max(1, min(len(jobs), os.cpu_count() or 1))
    with Manager() as manager, ProcessPoolExecutor(max_workers=workers) as pool:
        updates = manager.Queue()
        futures = {name: pool.submit(fn, *args, updates) for name, (fn, args) in jobs.items()}
        while not all(f.done() for f in futures.values()) or not updates.empty():
            try:
                name, kind, value = updates.get(timeout=0.2)
            except queue.Empty:
                continue
            if on_update:
                on_update(name, kind, value)
        return {name: f.result() for name, f in futures.items()}
