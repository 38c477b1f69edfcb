"""The batch engine: many bodies on Dask, one row each in the manifest as
they finish, then the results table and the report.

Default: a ``distributed.LocalCluster`` of worker processes, one thread
each, on this machine; given a scheduler address, the same tasks go to an
existing cluster. The engine places :func:`o3dbody.batch.worker.run_body`
tasks itself, one body at a time on each worker (a task restricted to that
worker), and watches them:

- a body's trouble is its row (status ``failed``, its exit code and line);
- a body running past ``timeout`` seconds (counted from its start message,
  :data:`o3dbody.batch.worker.TOPIC`, on the client's clock) is cancelled
  and its worker process killed (a Python thread cannot be stopped; the
  process can; its nanny starts a new one): status ``timeout``, exit code
  :data:`TIMEOUT_EXIT`, no body.json left. Since nothing else is placed on
  that worker, this touches no other body;
- a worker that dies under a body (killed, over the nanny's memory limit)
  is restarted by its nanny and the body placed once more on another
  worker; a second death makes it ``died``, exit code :data:`DIED_EXIT`.
  This retry is the engine's own, whatever the scheduler's
  ``allowed-failures`` (the local cluster's is 0).
"""

from __future__ import annotations

import logging
import os
import queue
import time
import uuid
from collections import deque
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

from ..errors import InputError, OutputError
from ..sweep.layout import DEFAULT_RESOLUTION
from .inputs import collect_inputs, file_sha256, unique_stems
from .manifest import MANIFEST, Row, append_row, latest_rows, options_key, read_manifest
from .results import write_results
from .worker import THREAD_ENV, TOPIC, BodyTask, WorkerSetup, run_body, thumbnails

__all__ = ["TIMEOUT_EXIT", "DIED_EXIT", "BATCH_FAILED", "DEFAULT_TIMEOUT", "TRANSFERS",
           "Summary", "Job", "plan", "local_cluster", "run_batch", "default_jobs"]

#: Exit code recorded for a body abandoned after the timeout (as timeout(1)).
TIMEOUT_EXIT = 124
#: Exit code recorded for a body whose worker died twice (128 + SIGKILL).
DIED_EXIT = 137
#: ``o3dbody batch``'s own exit code when any body did not succeed.
BATCH_FAILED = 9
#: Seconds a body may run.
DEFAULT_TIMEOUT = 300.0
#: Seconds to wait for a cluster that has no worker at all.
NO_WORKER_PATIENCE = 120.0
#: How inputs and outputs travel: ``path`` (workers read and write the same
#: paths: this machine, or a shared file system) or ``bytes`` (the client
#: sends the input's bytes and writes the outputs the worker sends back).
TRANSFERS = ("path", "bytes")

_log = logging.getLogger(__name__)


def default_jobs() -> int:
    """Worker processes by default: the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


@dataclass(frozen=True)
class Job:
    """One input of the batch: path, stem, sha256."""

    path: Path
    stem: str
    sha256: str


@dataclass(frozen=True)
class Summary:
    """What a batch did.

    Attributes
    ----------
    out : Path
    rows : tuple of Row
        The latest manifest row of every input, in input order (skipped
        inputs' rows are the earlier runs' ones).
    skipped : tuple of str
        Stems ``--resume`` found done.
    seconds : float
        Wall time of the whole batch.
    files : tuple of Path
        results.csv (and .parquet), report/index.html.
    """

    out: Path
    rows: tuple
    skipped: tuple = ()
    seconds: float = 0.0
    files: tuple = ()

    def count(self, status: str) -> int:
        return sum(r.status == status for r in self.rows)

    @property
    def all_ok(self) -> bool:
        return all(r.status == "ok" for r in self.rows)

    def line(self) -> str:
        """The final one-line summary."""
        ran = len(self.rows) - len(self.skipped)
        bad = len(self.rows) - self.count("ok")
        detail = [f"{self.count(s)} {s}" for s in ("timeout", "died") if self.count(s)]
        rate = f", {ran / self.seconds:.2f} bodies/s" if ran and self.seconds > 0 else ""
        return (f"o3dbody batch: {self.count('ok')} ok, {bad} failed"
                + (f" ({', '.join(detail)})" if detail else "")
                + (f", {len(self.skipped)} skipped (done before)" if self.skipped else "")
                + f" in {self.seconds:.1f} s{rate}; {self.out / MANIFEST}")


def plan(inputs, out, options: dict, resume: bool) -> tuple[list[Job], list[Job], dict]:
    """Inputs -> (all jobs in input order, jobs to run, manifest rows by key).

    With ``resume``, a job whose (stem, sha256, options) has an ``ok`` row
    and whose ``DIR/<stem>/body.json`` is there is not run again.
    """
    paths = [Path(p) for p in inputs]
    stems = unique_stems(paths)
    jobs = []
    for p, s in zip(paths, stems):
        try:
            sha = file_sha256(p)
        except OSError as exc:
            sha = f"unreadable: {exc.strerror or exc}"
        jobs.append(Job(p, s, sha))
    done = latest_rows(read_manifest(Path(out) / MANIFEST))
    key = options_key(options)
    todo = [j for j in jobs if not (resume and (r := done.get((j.stem, j.sha256, key)))
                                    and r.status == "ok"
                                    and (Path(out) / j.stem / "body.json").is_file())]
    return jobs, todo, done


#: Dask settings of the local cluster that only cost CPU here: the workers'
#: statistical profiler (a stack sample of every thread each 10 ms), the
#: 20 ms event-loop tick watch, work stealing (every body is placed).
#: Recommended for external workers too (docs/batch.md).
LEAN_CONFIG = {"distributed.worker.profile.enabled": False,
               "distributed.admin.tick.interval": "1s",
               "distributed.admin.system-monitor.interval": "2s",
               "distributed.scheduler.work-stealing": False}


def local_cluster(jobs: int, memory_limit="auto"):
    """A LocalCluster of ``jobs`` worker processes, one thread each, one
    BLAS/OpenMP thread (the nannies' environment), quiet (the engine reports
    deaths itself), its HTTP port a free one (no clash with a running
    cluster's 8787); the
    scheduler never retries a task itself (the engine does)."""
    import dask
    from distributed import LocalCluster

    with dask.config.set({"distributed.scheduler.allowed-failures": 0, **LEAN_CONFIG,
                          # Dask's MALLOC_TRIM_THRESHOLD_ (64 KiB) fixes glibc's
                          # mmap threshold: every large numpy temporary is then
                          # mapped and unmapped anew, +30-50 % CPU per body here.
                          "distributed.nanny.pre-spawn-environ": {
                              **{k: v for k, v in dask.config.get(
                                  "distributed.nanny.pre-spawn-environ", {}).items()
                                 if k != "MALLOC_TRIM_THRESHOLD_"},
                              **THREAD_ENV}}):
        return LocalCluster(n_workers=int(jobs), threads_per_worker=1, processes=True,
                            dashboard_address=":0", silence_logs=logging.CRITICAL,
                            memory_limit=memory_limit, env=dict(THREAD_ENV))


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def _task(job: Job, out: Path, options: dict, transfer: str, thumbs: bool) -> BodyTask:
    data = None
    if transfer == "bytes":
        try:
            data = job.path.read_bytes()
        except OSError:
            data = None  # the worker's reader says what is wrong
    return BodyTask(input=str(job.path), stem=job.stem, out=str(out / job.stem),
                    options=dict(options), data=data, thumbs=thumbs)


@dataclass
class _Watch:
    """A body on a worker: its future, the worker it was placed on, when it
    started there (its start message), how many times it was placed."""

    job: Job
    future: object = None
    worker: str = ""
    started: float | None = None
    pid: int = 0
    attempts: int = 0
    unstarted: int = 0
    workers: list = field(default_factory=list)


def run_batch(inputs, out, *, options: dict | None = None, jobs: int | None = None,
              scheduler: str | None = None, client=None, timeout: float = DEFAULT_TIMEOUT,
              resume: bool = False, report: bool = False, transfer: str = "path",
              memory_limit="auto", progress=None, on_start=None,
              connect_timeout: float = 20.0) -> Summary:
    """Run every body of ``inputs`` into ``out/<stem>/`` on Dask.

    Parameters
    ----------
    inputs : iterable of str or Path
        Files, folders, globs (:func:`o3dbody.batch.inputs.collect_inputs`);
        files inside ``out`` are never inputs.
    out : path
        The batch folder: ``<stem>/`` per body, manifest.csv, results.csv,
        report/.
    options : dict
        ``process`` keywords (up, front, units, resolution, strict); they
        are part of ``--resume``'s identity of a result.
    jobs : int, optional
        Worker processes of the local cluster (default: the cores).
    scheduler : str, optional
        ``tcp://host:port`` of a running Dask scheduler: use its workers.
    client : distributed.Client, optional
        An existing client (tests, notebooks): neither ``jobs`` nor
        ``scheduler`` is used, and it stays open.
    timeout : float
        Seconds a body may run before it is abandoned.
    resume : bool
        Skip bodies done before with the same bytes and options.
    report : bool
        Also write ``out/report/index.html``.
    transfer : {'path', 'bytes'}
        :data:`TRANSFERS`.
    memory_limit : str or int
        Per local worker (Dask's syntax, e.g. '2GB'); a worker over it is
        restarted by its nanny and its body counts as a worker death.
    progress : object, optional
        ``start(total, skipped)``, ``update(row)``, ``close()`` (the
        command's progress bar).
    on_start : callable, optional
        ``on_start(stem, worker, pid, attempt)`` when a body starts.
    connect_timeout : float
        Seconds to keep trying to reach ``scheduler``.

    Returns
    -------
    Summary

    Raises
    ------
    InputError
        No inputs, or one that does not exist.
    OutputError
        ``out`` or its manifest cannot be written.
    """
    from ..io.bundle import check_targets

    t0 = time.perf_counter()
    if transfer not in TRANSFERS:
        raise ValueError(f"transfer must be one of {TRANSFERS}, got {transfer!r}")
    options = {"up": "auto", "front": "auto", "units": "auto", "resolution": DEFAULT_RESOLUTION,
               "strict": False, **(options or {})}
    out = Path(out).absolute()
    check_targets(out, ())
    paths = [p for p in collect_inputs(inputs) if out not in p.parents]
    if not paths:
        raise InputError(f"every input lies inside the output folder '{out}'; "
                         "pass the scans' folder and another --out")
    out.mkdir(parents=True, exist_ok=True)
    all_jobs, todo, _ = plan(paths, out, options, resume)
    skipped = tuple(j.stem for j in all_jobs if j not in todo)
    key = options_key(options)
    own_cluster = own_client = None
    try:
        if todo or report:
            if client is None:
                from distributed import Client

                if scheduler:
                    try:
                        own_client = client = Client(scheduler, timeout=connect_timeout)
                    except (OSError, TimeoutError, ValueError) as exc:
                        raise InputError(f"cannot reach the Dask scheduler at '{scheduler}' "
                                         f"({type(exc).__name__}); check --scheduler") from None
                else:
                    own_cluster = local_cluster(jobs or default_jobs(), memory_limit)
                    own_client = client = Client(own_cluster)
            client.register_plugin(WorkerSetup())
        if progress is not None:  # once the workers are up: a fair rate and ETA
            progress.start(len(all_jobs), len(skipped))
        if todo:
            _run_jobs(client, todo, out, options, key, transfer, report, timeout,
                      progress, on_start)
        rows = _latest_for(all_jobs, out, key)
        files = _write_table(out, all_jobs, rows)
        if report:
            from .report import write_report

            _missing_thumbs(client, out, rows, transfer)
            files.append(write_report(out, rows))
    finally:
        if progress is not None:
            progress.close()
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()
    return Summary(out=out, rows=tuple(rows), skipped=skipped,
                   seconds=time.perf_counter() - t0, files=tuple(files))


def _latest_for(jobs, out: Path, key: str) -> list[Row]:
    done = latest_rows(read_manifest(out / MANIFEST))
    rows = []
    for j in jobs:
        r = done.get((j.stem, j.sha256, key))
        rows.append(r if r is not None else Row(
            input=str(j.path), sha256=j.sha256, stem=j.stem, status="failed", exit_code=1,
            message="no result recorded", seconds=0.0, cpu_seconds=0.0, peak_mb=0.0, version="",
            options=key))
    return rows


def _write_table(out: Path, jobs, rows) -> list[Path]:
    import json

    entries = []
    for r in rows:
        doc = None
        if r.status == "ok":
            try:
                doc = json.loads((out / r.stem / "body.json").read_text())
            except (OSError, ValueError):
                doc = None
        entries.append(({"stem": r.stem, "input": r.input, "status": r.status,
                         "exit_code": r.exit_code}, doc))
    return write_results(out, entries)


def _record(out: Path, job: Job, key: str, res: dict, w: _Watch, progress) -> Row:
    row = Row(input=str(job.path), sha256=job.sha256, stem=job.stem, status=res["status"],
              exit_code=int(res["exit_code"]), message=res.get("message", ""),
              seconds=float(res.get("seconds", 0.0)),
              cpu_seconds=float(res.get("cpu_seconds", 0.0)), peak_mb=float(res.get("peak_mb", 0.0)),
              version=res.get("version", ""), options=key, attempts=max(1, w.attempts),
              worker=res.get("worker") or w.worker, finished=_now())
    append_row(out / MANIFEST, row)
    if progress is not None:
        progress.update(row)
    return row


def _save_outputs(out: Path, job: Job, res: dict) -> dict:
    """The client's share of a finished body: its files (bytes mode) and
    thumbnails. A write failure becomes the body's failure."""
    from .worker import install_files

    try:
        if res.get("files") is not None and res["status"] == "ok":
            install_files(out / job.stem, res["files"])
        if res.get("thumbs"):
            _write_thumbs(out, job.stem, res["thumbs"])
    except OutputError as exc:
        res = {**res, "status": "failed", "exit_code": exc.exit_code, "message": str(exc)}
    return res


def _write_thumbs(out: Path, stem: str, pngs: dict) -> None:
    from ..io.bundle import atomic_write
    from .report import thumb_path

    for view, data in pngs.items():
        p = thumb_path(out, stem, view)
        p.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(p, lambda tmp, data=data: tmp.write_bytes(data))


def _run_jobs(client, todo, out: Path, options: dict, key: str, transfer: str, thumbs: bool,
              timeout: float, progress, on_start) -> None:
    """Place one body at a time on each worker (``workers=[address]``), so
    that restarting a worker for a timeout or losing one can only touch the
    body known to be on it; watch starts, ends, timeouts and deaths."""
    import threading

    from distributed import wait

    events: queue.SimpleQueue = queue.SimpleQueue()
    client.subscribe_topic(TOPIC, lambda ev: events.put(ev[1]))
    waiting = deque(_Watch(j) for j in todo)
    live: dict[str, _Watch] = {}          # stem -> placed body
    restarting: dict[str, threading.Thread] = {}
    idle_since = None
    workers: set = set()
    try:
        seen = 0.0
        while waiting or live:
            restarted = [a for a, t in restarting.items() if not t.is_alive()]
            restarting = {a: t for a, t in restarting.items() if t.is_alive()}
            if restarted or not workers or time.monotonic() - seen > 1.0:
                # the cluster's workers: each second, and as soon as a restart is over
                workers = set(client.scheduler_info(n_workers=-1).get("workers", {}))
                seen = time.monotonic()
            for stem, w in list(live.items()):
                if w.worker not in workers and not w.future.done():
                    # its worker died (killed, memory limit) with the body on it
                    client.cancel([w.future], force=True)
                    del live[stem]
                    if w.started is None and w.unstarted < 2:
                        w.attempts -= 1  # gone before the body began: not its fault
                        w.unstarted += 1
                    _retry_or_died(out, key, w, waiting, progress)
            busy = {w.worker for w in live.values()} | set(restarting)
            for addr in sorted(workers - busy):
                if not waiting:
                    break
                w = waiting.popleft()
                w.worker, w.started, w.pid = addr, None, 0
                w.attempts += 1
                w.workers.append(addr)
                w.future = client.submit(
                    run_body, _task(w.job, out, options, transfer, thumbs),
                    key=f"o3dbody-{w.job.stem}-{uuid.uuid4().hex[:8]}", workers=[addr],
                    allow_other_workers=False, pure=False, retries=0)
                live[w.job.stem] = w
            if not live:
                # every worker restarting, or a cluster without workers yet
                if workers or restarting:
                    idle_since = None
                elif idle_since is None:
                    idle_since = time.monotonic()
                elif time.monotonic() - idle_since > NO_WORKER_PATIENCE:
                    raise InputError(f"the Dask cluster has had no worker for "
                                     f"{NO_WORKER_PATIENCE:g} s; start some (dask worker "
                                     "ADDRESS --nthreads 1) and rerun with --resume")
                time.sleep(0.2)
                continue
            try:
                wait([w.future for w in live.values()], timeout=0.5,
                     return_when="FIRST_COMPLETED")
            except TimeoutError:  # nothing finished in the last 0.5 s
                pass
            _drain(events, live, on_start)
            for stem, w in list(live.items()):
                if w.future.done():
                    del live[stem]
                    if _killed(w.future):
                        _retry_or_died(out, key, w, waiting, progress)
                    else:
                        _finish(out, key, w, progress)
            now = time.monotonic()
            for stem, w in list(live.items()):
                if w.started is not None and now - w.started > timeout:
                    del live[stem]
                    restarting[w.worker] = _abandon(client, out, key, w, timeout, progress,
                                                    transfer)
    finally:
        try:
            client.unsubscribe_topic(TOPIC)
        except Exception:  # noqa: BLE001 - a client already closing
            pass
        for t in restarting.values():
            t.join(timeout=60)


def _killed(fut) -> bool:
    if fut.status != "error":
        return False
    return type(fut.exception()).__name__ == "KilledWorker"


def _retry_or_died(out: Path, key: str, w: _Watch, waiting: deque, progress) -> None:
    """A body whose worker died under it: once more first (on another
    worker, at the front of the queue), then a ``died`` row."""
    if w.attempts < 2:
        waiting.appendleft(w)
        return
    res = {"status": "died", "exit_code": DIED_EXIT, "worker": w.worker,
           "message": (f"its worker died {w.attempts} times while running it (killed, or over "
                       "the memory limit); try it alone with 'o3dbody run'")}
    _record(out, w.job, key, res, w, progress)


def _drain(events, live: dict, on_start) -> None:
    """Start messages -> the placed bodies' start times (the timeout's
    clock is the client's)."""
    while True:
        try:
            msg = events.get_nowait()
        except queue.Empty:
            return
        w = live.get(msg.get("stem")) if isinstance(msg, dict) else None
        if w is None or msg.get("event") != "start" or msg.get("worker") != w.worker:
            continue
        w.started, w.pid = time.monotonic(), int(msg.get("pid", 0))
        if on_start is not None:
            on_start(w.job.stem, w.worker, w.pid, w.attempts)


def _finish(out: Path, key: str, w: _Watch, progress) -> None:
    fut = w.future
    if fut.status == "finished":
        res = _save_outputs(out, w.job, fut.result())
    else:
        exc = fut.exception() if fut.status == "error" else None
        text = str(exc).splitlines()[0] if exc is not None and str(exc) else fut.status
        res = {"status": "failed", "exit_code": 1,
               "message": f"the task failed on the cluster: {type(exc).__name__}: {text}"}
    _record(out, w.job, key, res, w, progress)
    fut.release()


def _local_hosts() -> set:
    import socket

    hosts = {"127.0.0.1", "localhost", "::1", "[::1]"}
    try:
        name = socket.gethostname()
        hosts |= {name, socket.gethostbyname(name)}
    except OSError:
        pass
    return hosts


def _dead(pid: int) -> bool:
    """The process is gone or a zombie (its nanny has not reaped it yet)."""
    try:
        text = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return True
    return "\nState:\tZ" in text or "\nState:\tX" in text


def _kill(client, w: _Watch) -> None:
    """End the worker process running an abandoned body at once (SIGKILL: a
    graceful restart would wait for the body, which may then finish and
    write). Its nanny starts a new worker. A worker on this machine is
    killed by its pid and waited for; another through Dask."""
    import signal

    host = w.worker.split("://")[-1].rsplit(":", 1)[0]
    if w.pid and host in _local_hosts() and Path(f"/proc/{w.pid}").exists():
        try:
            os.kill(w.pid, signal.SIGKILL)
        except OSError:
            pass
        t_end = time.monotonic() + 10
        while not _dead(w.pid) and time.monotonic() < t_end:
            time.sleep(0.02)
        return
    from .worker import kill_this_worker

    try:
        client.run(kill_this_worker, workers=[w.worker], wait=False)
    except Exception as exc:  # noqa: BLE001 - the worker is already gone
        _log.warning("could not stop worker %s: %s", w.worker, exc)


def _abandon(client, out: Path, key: str, w: _Watch, timeout: float, progress,
             transfer: str):
    """A body past its time: cancel it and kill its worker process (a
    running thread cannot be stopped; its process can); the body's folder
    keeps no body.json; record the timeout. Returns a thread that ends when
    the scheduler has dropped the worker (no body is placed there until)."""
    import threading

    waited = time.monotonic() - (w.started or time.monotonic())
    client.cancel([w.future], force=True)
    _kill(client, w)
    if transfer == "path":
        try:  # it may have finished in the instant before the kill
            (out / w.job.stem / "body.json").unlink(missing_ok=True)
        except OSError:
            pass

    def gone():
        t_end = time.monotonic() + 30
        while time.monotonic() < t_end:
            try:
                if w.worker not in client.scheduler_info(n_workers=-1).get("workers", {}):
                    return
            except Exception:  # noqa: BLE001 - a client closing
                return
            time.sleep(0.2)

    t = threading.Thread(target=gone, name="o3dbody-restart", daemon=True)
    t.start()
    res = {"status": "timeout", "exit_code": TIMEOUT_EXIT, "seconds": waited,
           "message": f"abandoned after {timeout:g} s (--timeout); its worker process was "
                      "stopped (its nanny starts a new one)",
           "worker": w.worker}
    _record(out, w.job, key, res, w, progress)
    return t


def _missing_thumbs(client, out: Path, rows, transfer: str) -> None:
    """Thumbnails of ok bodies that have none yet (done by an earlier
    batch, or rendered nowhere): on the cluster when there is one."""
    from .report import thumb_path
    from .worker import THUMB_VIEWS

    need = [r for r in rows if r.status == "ok"
            and not all(thumb_path(out, r.stem, v).is_file() for v in THUMB_VIEWS)]
    if not need:
        return
    if client is None:
        results = []
        for r in need:
            try:
                results.append(thumbnails(out / r.stem))
            except Exception as exc:  # noqa: BLE001 - the report shows no thumbnail
                _log.warning("no thumbnail for %s: %s", r.stem, exc)
                results.append({})
    else:
        futs = []
        for r in need:
            files = None
            if transfer == "bytes":
                folder = out / r.stem
                files = {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}
            futs.append(client.submit(thumbnails, str(out / r.stem), files, pure=False))
        results = []
        for f in futs:
            try:
                results.append(f.result())
            except Exception as exc:  # noqa: BLE001
                _log.warning("no thumbnail: %s", exc)
                results.append({})
    for r, pngs in zip(need, results):
        if pngs:
            _write_thumbs(out, r.stem, pngs)
