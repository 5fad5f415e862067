"""Dask backend for chunked runs (optional: ``pip install 'ftsc[distributed]'``).

Chunks are submitted to an existing ``dask.distributed`` scheduler, or to a
``LocalCluster`` started here; each worker runs the compiled batch kernel.
Results come back as they finish and are checkpointed by the caller.
"""

from __future__ import annotations

__all__ = ["map_chunks", "require_distributed"]

INSTALL_HINT = "the Dask backend needs dask.distributed: pip install 'ftsc[distributed]'"


def require_distributed():
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise ImportError(INSTALL_HINT) from None
    return distributed


def map_chunks(scheduler: str, spec: dict, chunks, finished, plant, controller) -> None:
    """Run ``run_chunk(spec, start, size, plant, controller)`` for each ``(c, start, size)``; call ``finished(c, data)``."""
    distributed = require_distributed()
    from .montecarlo import run_chunk

    if not chunks:
        return
    cluster = None
    if scheduler == "local":
        cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                           dashboard_address=None)
        client = distributed.Client(cluster)
    else:
        try:
            client = distributed.Client(scheduler, timeout="20s")
        except OSError as e:
            raise ValueError(f"cannot reach the Dask scheduler at {scheduler}: {e}") from None
    try:
        futures = {}
        for c, start, size in chunks:
            fut = client.submit(run_chunk, spec, start, size, plant, controller, 1,
                                key=f"ftsc-chunk-{spec['seed']}-{c}-{start}", pure=False)
            futures[fut] = c
        for fut in distributed.as_completed(list(futures)):
            finished(futures[fut], fut.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
