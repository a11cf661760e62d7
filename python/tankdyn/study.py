"""Design studies from Python: the study files of ``tankdyn study`` (docs/studies.md), run
here, or case by case on a Dask cluster (any ``dask.distributed`` client: a ``LocalCluster``,
Slurm or PBS through dask-jobqueue, Kubernetes), into the same table.

>>> import tankdyn
>>> study = tankdyn.Study("studies/road_seeds_mc.toml")
>>> table = study.run("results/mc")                      # local, one case after another
>>> table = study.run("results/mc", client=client)       # on the cluster's workers

Each case runs in the Rust library (the GIL released) on whichever process holds it; the rows
come back as the JSON lines of ``rows.jsonl`` and the library writes ``study.csv``,
``study.parquet`` and ``study_stats.csv`` from them exactly as ``tankdyn study run`` does, so the
table does not depend on where the cases ran.
"""

from __future__ import annotations

import functools
import json
import os
from typing import Any, Iterable

from . import _tankdyn

__all__ = ["Study"]


@functools.lru_cache(maxsize=8)
def _plan(path: str) -> "_tankdyn.Study":
    # one plan per worker process and study file (planning loads every case's scenario once)
    return _tankdyn.Study(path)


def _run_case(path: str, index: int, folder: str) -> str:
    """Runs case ``index`` of the study file ``path`` (on a Dask worker): its JSON row."""
    return _plan(path).run_case(index, folder)


class Study:
    """A study file planned: its cases, run locally or on a Dask client.

    ``path``: the study file (TOML). Raises :class:`tankdyn.InputError` with the file, line and
    key of the first problem.
    """

    def __init__(self, path: str | os.PathLike[str]):
        self.path = os.fspath(path)
        self._study = _tankdyn.Study(self.path)

    @property
    def n_cases(self) -> int:
        """Number of cases (design points × road seeds)."""
        return self._study.n_cases

    @property
    def columns(self) -> list[str]:
        """The varied parameters' paths (the table's parameter columns)."""
        return list(self._study.columns)

    @property
    def fingerprint(self) -> str:
        """Identifies the cases (tankdyn's version, the scenario, every case's overrides)."""
        return self._study.fingerprint

    def cases(self) -> list[dict[str, Any]]:
        """Every case: ``index``, ``point``, ``seed``, ``values`` (as written), ``sets``."""
        return [json.loads(c) for c in self._study.cases_json()]

    def run(self, out: str | os.PathLike[str], client: Any = None, *, force: bool = False):
        """Runs every case and writes the study's tables into the folder ``out``; returns
        ``study.parquet`` as a pandas DataFrame (needs pyarrow).

        ``client``: a ``dask.distributed.Client`` to run the cases on its workers (one task a
        case, results gathered in case order), or ``None`` to run them here one after another.
        ``force``: write into a folder that holds an earlier study.
        """
        import pandas as pd

        out = os.fspath(out)
        self._study.prepare_folder(out, force)
        n = self.n_cases
        if client is None:
            rows: Iterable[str] = [self._study.run_case(i, out) for i in range(n)]
        else:
            futures = client.map(
                _run_case, [self.path] * n, list(range(n)), [out] * n, pure=False
            )
            rows = client.gather(futures)
        self._study.write_tables(list(rows), out)
        return pd.read_parquet(os.path.join(out, "study.parquet"))

    def __repr__(self) -> str:
        return f"Study({self.path!r}, {self.n_cases} cases)"
