"""Running analyze_bag_task over many bags: serially, on a local Dask cluster, or on an
existing Dask scheduler (dask.distributed). Each bag is one task that streams its own file;
the scheduler retries a task whose worker died (tasks are idempotent: their outputs appear
atomically, and a done bag is skipped)."""
from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Callable

from ..io.batch import analyze_bag_task


def run_batch(bags: list[Path], dataset: Path, *, workers: int = 0, scheduler: str | None = None,
              track: str = "metro-tangent-dtvi", speed_m_s: float = 0.0,
              channel_map: dict | None = None,
              on_result: Callable[[dict, object], None] | None = None,
              client=None) -> list[dict]:
    """Results of every bag (in completion order). ``workers=0`` and no scheduler: serial,
    in this process. ``on_result(result, client)`` is called as each bag completes.
    ``client``: an existing dask.distributed Client to use (it is left open)."""
    dataset.mkdir(parents=True, exist_ok=True)
    kw = {"dataset": str(dataset), "track": track, "speed_m_s": speed_m_s,
          "channel_map": channel_map}
    results = []
    if not workers and not scheduler and client is None:
        for b in bags:
            r = analyze_bag_task(str(b), **kw)
            results.append(r)
            if on_result:
                on_result(r, None)
        return results
    from dask.distributed import Client, LocalCluster, as_completed

    cluster, own = None, client is None
    if client is not None:
        pass
    elif scheduler:
        client = Client(scheduler)
    else:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=40)
        client = Client(cluster)
    try:
        futures = client.map(analyze_bag_task, [str(b) for b in bags], pure=False, retries=3,
                             **kw)
        for fut in as_completed(futures):
            r = fut.result()
            results.append(r)
            if on_result:
                on_result(r, client)
    finally:
        if own:
            client.close()
        if cluster is not None:
            cluster.close()
    return results


def worker_pids(client) -> list[int]:
    """Process ids of the cluster's workers (for tests that kill one)."""
    return sorted(client.run(os.getpid).values())


def print_progress(total: int):
    done = [0]

    def show(r: dict, _client) -> None:
        done[0] += 1
        extra = r.get("error") or f"{r.get('passes', 0)} passes"
        print(f"[{done[0]}/{total}] {r['status']:8s} {r['bag']}: {extra}", file=sys.stderr,
              flush=True)
    return show
