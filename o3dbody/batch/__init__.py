"""Many bodies: ``o3dbody batch`` on Dask (:mod:`.engine`), the manifest
(:mod:`.manifest`), the results table (:mod:`.results`), the HTML report
(:mod:`.report`), what runs on a worker (:mod:`.worker`), the inputs and
their stems (:mod:`.inputs`), progress on a terminal (:mod:`.progress`).
See docs/batch.md.

Names are loaded on first use, so that ``o3dbody run`` (which uses
:mod:`.inputs` and :mod:`.progress`) does not import Dask.
"""

import importlib

_WHERE = {
    "run_batch": "engine", "local_cluster": "engine", "Summary": "engine",
    "TIMEOUT_EXIT": "engine", "DIED_EXIT": "engine", "BATCH_FAILED": "engine",
    "DEFAULT_TIMEOUT": "engine",
    "collect_inputs": "inputs", "unique_stems": "inputs", "file_sha256": "inputs",
    "MANIFEST": "manifest", "Row": "manifest", "read_manifest": "manifest",
    "RESULTS": "results", "columns_for": "results", "write_results": "results",
    "read_results": "results", "table_of_folders": "results",
    "write_report": "report",
}

__all__ = sorted(_WHERE)


def __getattr__(name):
    if name in _WHERE:
        return getattr(importlib.import_module(f"{__name__}.{_WHERE[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
