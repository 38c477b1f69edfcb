"""What runs on a Dask worker: one body (:func:`run_body`), the thumbnails
of one output folder (:func:`thumbnails`), and the worker's set-up
(:class:`WorkerSetup`: one BLAS/OpenMP thread, o3dbody and Open3D imported
once, before the first body).

A task never raises for a body's own trouble: it returns the outcome (status,
exit code, one-line message, seconds, peak memory), so a failing body never
stops the others. Only the death of its worker process (a kill, the nanny's
memory limit) or an abandoned timeout end a task from outside.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from distributed.diagnostics.plugin import WorkerPlugin

__all__ = ["TOPIC", "THREAD_ENV", "relax_malloc", "kill_this_worker", "BodyTask", "run_body", "thumbnails", "WorkerSetup",
           "install_files", "reset_peak", "peak_mb", "THUMB_VIEWS", "THUMB_LAYERS",
           "THUMB_SIZE"]

#: Dask event topic of the tasks' start messages (the client's timeouts and
#: attempt counts are taken from them).
TOPIC = "o3dbody-batch"

#: Thread settings of a worker process, set before numpy loads: bodies run
#: in parallel processes, one thread each (the pipeline's products are tiny,
#: threads only contend, and one thread gives the same bits everywhere).
THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
              "NUMEXPR_NUM_THREADS": "1", "VECLIB_MAXIMUM_THREADS": "1"}

#: Thumbnails of the report: views, layers (points, skeleton, sweep), size.
THUMB_VIEWS = ("front", "side")
THUMB_LAYERS = ("clean", "joints", "bones", "sweep")
THUMB_SIZE = (200, 260)


@dataclass(frozen=True)
class BodyTask:
    """One body to run.

    Attributes
    ----------
    input : str
        Absolute input path as the client sees it (recorded as body.json's
        ``input_path``; read by the worker unless ``data`` is given).
    stem : str
    out : str
        ``DIR/<stem>``, written by the worker unless ``data`` is given.
    options : dict
        ``process`` keywords: up, front, units, resolution, strict.
    data : bytes or None
        The input's bytes (``--transfer bytes``): the worker runs in a
        temporary folder of its own and returns the output files' bytes.
    thumbs : bool
        Also render the report's thumbnails.
    """

    input: str
    stem: str
    out: str
    options: dict = field(default_factory=dict)
    data: bytes | None = None
    thumbs: bool = False


def _status_path() -> Path:
    return Path(f"/proc/{os.getpid()}/status")


def reset_peak() -> bool:
    """Reset this process's peak resident size (Linux ``clear_refs`` 5), so
    that :func:`peak_mb` then gives the peak of what follows; False where
    the kernel does not allow it (then :func:`peak_mb` is the process's
    lifetime peak)."""
    try:
        with open(f"/proc/{os.getpid()}/clear_refs", "w") as fh:
            fh.write("5")
        return True
    except OSError:
        return False


def peak_mb() -> float:
    """Peak resident memory of this process (MB), since :func:`reset_peak`."""
    try:
        m = re.search(r"VmHWM:\s+(\d+)\s+kB", _status_path().read_text())
        if m:
            return int(m.group(1)) / 1024.0
    except OSError:
        pass
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _worker():
    try:
        from distributed import get_worker

        return get_worker()
    except (ImportError, ValueError):
        return None


def _announce(task: BodyTask) -> str:
    """Tell the client the body starts here (its timeout counts from now)."""
    w = _worker()
    if w is None:
        return ""
    w.log_event(TOPIC, {"event": "start", "stem": task.stem, "worker": w.address,
                        "pid": os.getpid()})
    return w.address


def _error_outcome(exc: BaseException) -> tuple[str, int, str]:
    from ..errors import O3dBodyError

    if isinstance(exc, O3dBodyError):
        return "failed", exc.exit_code, str(exc)
    if isinstance(exc, MemoryError):
        return "failed", 4, "out of memory; downsample the input first"
    msg = str(exc).splitlines()[0] if str(exc) else ""
    return "failed", 1, (f"internal error: {type(exc).__name__}: {msg} "
                         "(a bug; rerun this input with 'o3dbody run --debug' and report it)")


def run_body(task: BodyTask) -> dict:
    """Run one body as ``o3dbody run INPUT --out DIR/<stem>`` does.

    Parameters
    ----------
    task : BodyTask

    Returns
    -------
    dict
        ``status`` ('ok' or 'failed'), ``exit_code``, ``message``,
        ``seconds``, ``cpu_seconds``, ``peak_mb``, ``version``, ``worker``, ``doc`` (body.json
        or None), ``files`` (name -> bytes with ``task.data``, else None),
        ``thumbs`` (view -> PNG bytes), ``thumb_error``.
    """
    from .. import __version__
    from ..io.bundle import BODY_JSON, prepare_output, write_bundle
    from ..pipeline import process

    address = _announce(task)
    reset_peak()
    t0, c0 = time.perf_counter(), time.process_time()
    tmp = None
    out = {"status": "ok", "exit_code": 0, "message": "", "doc": None, "files": None,
           "thumbs": {}, "thumb_error": "", "version": __version__, "worker": address}
    try:
        if task.data is not None:
            tmp = Path(tempfile.mkdtemp(prefix="o3dbody-batch-"))
            src = tmp / Path(task.input).name
            src.write_bytes(task.data)
            folder = tmp / "out"
        else:
            src, folder = Path(task.input), Path(task.out)
        # As `run`: an unwritable folder fails before the pipeline, a stale
        # body.json goes first.
        prepare_output(folder)
        result = process(src, **task.options)
        write_bundle(result, folder, input_path=task.input)
        out["doc"] = json.loads((folder / BODY_JSON).read_text())
        if task.data is not None:
            out["files"] = {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}
        out["seconds_body"] = time.perf_counter() - t0
        out["cpu_body"] = time.process_time() - c0
        if task.thumbs:
            out["thumbs"], out["thumb_error"] = _thumbs_or_error(folder)
    except Exception as exc:  # noqa: BLE001 - every body's trouble is its row
        out["status"], out["exit_code"], out["message"] = _error_outcome(exc)
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    out["seconds"] = out.pop("seconds_body", time.perf_counter() - t0)
    out["cpu_seconds"] = out.pop("cpu_body", time.process_time() - c0)
    out["peak_mb"] = round(peak_mb(), 1)
    return out


def _thumbs_or_error(folder: Path) -> tuple[dict, str]:
    from ..errors import O3dBodyError

    try:
        return thumbnails(folder), ""
    except O3dBodyError as exc:  # no renderer here: the report says so
        return {}, str(exc)


def thumbnails(folder, files: dict | None = None) -> dict:
    """Front and side renders of an output folder's points, skeleton and
    sweep, as ``o3dbody render DIR --view V --layers clean,joints,bones,sweep``
    draws them (:data:`THUMB_SIZE` pixels).

    Parameters
    ----------
    folder : path
        An ``o3dbody run`` output folder (read unless ``files`` is given).
    files : dict of str -> bytes, optional
        The folder's files, when the worker cannot read it (written to a
        temporary folder first).

    Returns
    -------
    dict
        view -> PNG bytes.

    Raises
    ------
    RenderError
        No way to render offscreen here.
    """
    from ..viz import load_scene, render_image, write_png

    tmp = Path(tempfile.mkdtemp(prefix="o3dbody-thumb-"))
    try:
        if files is not None:
            folder = tmp / "out"
            folder.mkdir()
            for name, data in files.items():
                (folder / name).write_bytes(data)
        scene = load_scene(folder, with_raw=False)
        layers = [n for n in THUMB_LAYERS if not scene.layer(n).empty]
        pngs = {}
        for view in THUMB_VIEWS:
            img = render_image(scene, width=THUMB_SIZE[0], height=THUMB_SIZE[1], view=view,
                               layers=layers)
            p = tmp / f"{view}.png"
            write_png(img, p)
            pngs[view] = p.read_bytes()
        return pngs
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def install_files(folder, files: dict) -> None:
    """Write an output folder from its files' bytes (``--transfer bytes``),
    with the bundle's guarantees: a stale body.json goes first, every file
    is written through a temporary and renamed, body.json last.

    Raises
    ------
    OutputError
        The folder cannot be written.
    """
    from ..errors import OutputError
    from ..io.bundle import BODY_JSON, atomic_write, prepare_output

    folder = Path(folder)
    prepare_output(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        for name in sorted(files, key=lambda n: n == BODY_JSON):
            data = files[name]
            atomic_write(folder / name, lambda tmp, data=data: tmp.write_bytes(data))
    except OSError as exc:
        raise OutputError(f"cannot write to '{folder}': {exc.strerror or exc}; "
                          "choose another --out folder") from None


def kill_this_worker() -> None:
    """SIGKILL to this process (``client.run`` on a worker whose body ran
    past its timeout: its nanny starts a new worker)."""
    import signal

    os.kill(os.getpid(), signal.SIGKILL)


def relax_malloc() -> bool:
    """Undo Dask's ``MALLOC_TRIM_THRESHOLD_`` in this process (glibc only).

    Dask's nannies set it (64 KiB) to hand memory back to the system, but any
    such setting also fixes glibc's mmap threshold at 128 KiB: every large
    numpy temporary of a body is then mapped and unmapped anew, page faults
    included, which cost 30-50 % more CPU per body here. Large mmap and trim
    thresholds (64 MiB, 256 MiB) let the heap reuse that memory; a worker
    keeps at most that much more between bodies.
    """
    import ctypes
    import ctypes.util

    name = ctypes.util.find_library("c")
    if not name:
        return False
    try:
        libc = ctypes.CDLL(name)
        m_trim_threshold, m_mmap_threshold = -1, -3
        return bool(libc.mallopt(m_mmap_threshold, 64 << 20)
                    and libc.mallopt(m_trim_threshold, 256 << 20))
    except (OSError, AttributeError):
        return False


class WorkerSetup(WorkerPlugin):
    """Dask worker plugin: one thread for BLAS and OpenMP (threadpoolctl;
    the environment of :data:`THREAD_ENV` is the nanny's job, before numpy
    loads), then o3dbody's pipeline, viewer and Open3D imported once, so no
    body pays for them. Runs on every worker, also those that join or are
    restarted later.
    """

    name = "o3dbody-batch-setup"
    idempotent = True

    def setup(self, worker=None):
        for k, v in THREAD_ENV.items():
            os.environ.setdefault(k, v)
        t0 = time.perf_counter()
        import open3d  # noqa: F401
        from threadpoolctl import threadpool_limits

        from .. import pipeline  # noqa: F401
        from ..io import bundle  # noqa: F401

        threadpool_limits(limits=1)
        bundle.load_exporters()
        if "MALLOC_TRIM_THRESHOLD_" in os.environ:
            relax_malloc()
        if worker is not None:
            worker.o3dbody_import_seconds = time.perf_counter() - t0

