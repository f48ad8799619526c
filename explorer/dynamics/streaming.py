"""Streaming a large posture set to a file: the grid in chunks, optionally over worker processes,
written as CSV or Parquet one chunk at a time (bounded memory at any size)."""

from __future__ import annotations

import concurrent.futures as cf
import os
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from explorer.dynamics import grid
from explorer.dynamics.evaluation import Options, evaluate
from explorer.errors import InputError
from explorer.osim.loading import load_model

PARQUET_NEEDS = "writing .parquet needs pyarrow: pip install 'explorer[parquet]' (or pyarrow), or use .csv"


class TableWriter:
    """Appends long-table blocks to a .csv or .parquet file (one Parquet row group per block)."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self.kind = self.path.suffix.lower()
        if self.kind not in (".csv", ".parquet"):
            raise InputError(f"{self.path}: use a .csv or .parquet file name")
        if not self.path.parent.is_dir():
            raise InputError(f"--out {self.path}: its folder {str(self.path.parent)!r} does not exist")
        self.rows = 0
        self.postures = 0
        self._writer = None
        if self.kind == ".parquet":
            try:
                import pyarrow  # noqa: F401
                import pyarrow.parquet  # noqa: F401
            except ImportError:
                raise InputError(PARQUET_NEEDS) from None

    def write(self, block: grid.TableBlock) -> None:
        cols = block.columns(first=self.postures)
        if self.kind == ".csv":
            import pandas as pd

            pd.DataFrame(cols).to_csv(self.path, mode="w" if self._writer is None else "a",
                                      header=self._writer is None, index=False)
            self._writer = True
        else:
            import pyarrow as pa
            import pyarrow.parquet as pq

            m, n = len(block.muscles), len(block)
            arrays = {k: (pa.DictionaryArray.from_arrays(np.tile(np.arange(m, dtype=np.int32), n), pa.array(block.muscles))
                          if k == "muscle" else pa.array(v)) for k, v in cols.items()}
            table = pa.table(arrays)
            if self._writer is None:
                # zstd, dictionary only for the muscle names: measured the best size for the time
                self._writer = pq.ParquetWriter(self.path, table.schema, compression="zstd", use_dictionary=["muscle"])
            self._writer.write_table(table)
        self.postures += len(block)
        self.rows += len(block) * len(block.muscles)

    def close(self) -> None:
        if self.kind == ".parquet" and self._writer is not None:
            self._writer.close()


# ---------------------------------------------------------------------------------------------
# The grid in chunks of box rows; each chunk one task, in the calling process or in a worker.

_worker_model = None
_worker_generic = None


def _init_worker(model_spec, generic_spec=None) -> None:
    global _worker_model, _worker_generic
    _worker_model = load_model(model_spec)
    _worker_generic = None if generic_spec is None else load_model(generic_spec)


def with_generic(block: grid.TableBlock, generic_result) -> grid.TableBlock:
    """`block` with the generic model's support and progression at the same postures beside each muscle's,
    the difference (this model - generic) and its share in % of |generic| (NaN where the generic's is ~0)."""
    idx = [generic_result.muscles.index(m) for m in block.muscles]
    for q in ("support", "progression"):
        g = getattr(generic_result, q)[:, idx]
        d = block.per_muscle[q] - g
        with np.errstate(divide="ignore", invalid="ignore"):
            share = np.where(np.abs(g) > 1e-9, 100.0 * d / np.abs(g), np.nan)
        block.per_muscle.update({f"{q}_generic": np.ascontiguousarray(g), f"{q}_difference": d, f"{q}_share_pct": share})
    return block


def _grid_task(step: float, start: int, stop: int, options: Options, model=None, generic=None) -> grid.TableBlock | None:
    postures = grid.box_postures(step, start, stop)
    if not len(postures):
        return None
    block = grid.table_block(evaluate(model or _worker_model, postures, options=options))
    generic = generic if model is not None else _worker_generic
    if generic is not None:
        block = with_generic(block, evaluate(generic, postures, options=options))
    return block


def grid_blocks(model_spec, step: float, chunk: int, options: Options, workers: int = 1,
                progress=None, generic_spec=None) -> Iterator[grid.TableBlock]:
    """The long-table blocks of `momentum_transfer_grid(step)`, in order. `workers` > 1 evaluates
    chunks in that many processes, a few chunks ahead of the consumer (bounded memory).
    `progress(box_rows_done)` is called after each chunk. `generic_spec`: a model (name or path)
    evaluated at the same postures, its potentials beside (`with_generic`)."""
    total = grid.box_size(step)
    tasks = [(start, min(start + chunk, total)) for start in range(0, total, chunk)]
    if workers <= 1:
        model = load_model(model_spec)
        generic = None if generic_spec is None else load_model(generic_spec)
        for start, stop in tasks:
            block = _grid_task(step, start, stop, options, model, generic)
            if progress:
                progress(stop - start)
            if block is not None:
                yield block
        return
    with cf.ProcessPoolExecutor(workers, initializer=_init_worker, initargs=(model_spec, generic_spec)) as pool:
        pending = []
        todo = iter(tasks)
        for start, stop in todo:  # keep 2 chunks per worker in flight
            pending.append((stop - start, pool.submit(_grid_task, step, start, stop, options)))
            if len(pending) >= 2 * workers:
                break
        while pending:
            size, future = pending.pop(0)
            block = future.result()
            nxt = next(todo, None)
            if nxt is not None:
                pending.append((nxt[1] - nxt[0], pool.submit(_grid_task, step, nxt[0], nxt[1], options)))
            if progress:
                progress(size)
            if block is not None:
                yield block


def default_workers() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1
