"""The command line under bad conditions (docs/bad-input.md): ``--up -x``
typed with a space, output folders that cannot take a run, a run cut short
by SIGINT, SIGTERM or SIGKILL at any moment. Real bodies, real processes."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

from o3dbody.cli import build_parser, main
from o3dbody.cli.options import join_axis_values
from o3dbody.errors import EXIT_CODES, OutputError, Terminated
from o3dbody.io.bundle import (BODY_JSON, TMP_PREFIX, WRITERS, load_exporters, register_writer,
                               remove_temporaries, write_bundle)
from tools.makehuman import load_body, write_ply

ROOT = Path(__file__).resolve().parent.parent

#: A pid no process can have (above Linux's largest pid_max, 2**22).
DEAD_PID = 2 ** 22 + 1

#: The stale set an earlier run left: a script must never take it for a new
#: result, and a failed run must not mix its files into it.
OLD = {BODY_JSON: b'{"schema": "o3dbody.body/1", "old": true}\n', "clean.ply": b"old clean\n"}

#: What a signal ends the command with: exit code and its one line.
ENDS = {signal.SIGINT: (130, "o3dbody: interrupted\n"),
        signal.SIGTERM: (143, "o3dbody: terminated\n")}


# --------------------------------------------------------------- helpers

@pytest.fixture(scope="module")
def body_ply(tmp_path_factory) -> Path:
    """The bundled average woman, as a user's binary PLY (paper frame, m)."""
    v, t, _ = load_body("f_avg")
    p = tmp_path_factory.mktemp("body") / "f_avg.ply"
    write_ply(p, v, t)
    return p


@pytest.fixture(scope="module")
def result(body_ply):
    from o3dbody import process

    return process(body_ply)


def run_cli(capsys, *argv):
    code = main([str(a) for a in argv])
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def one_line(err: str) -> str:
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("o3dbody: "), err
    assert "Traceback" not in err
    return lines[0]


def temporaries(out: Path) -> list[str]:
    return sorted(n for n in os.listdir(out) if n.startswith(TMP_PREFIX)) if out.is_dir() else []


def write_old_set(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for name, data in OLD.items():
        (out / name).write_bytes(data)


def folder_state(out: Path) -> str:
    """How a run left ``out`` (which held :data:`OLD` or nothing before it),
    failing the test if it is not consistent: 'old' (untouched), 'none' (no
    body.json, and only old files, unchanged) or 'new' (a complete new set:
    every file body.json lists, and nothing else but untouched old files).
    Never a temporary."""
    assert not temporaries(out), temporaries(out)
    names = set(os.listdir(out)) if out.is_dir() else set()
    if BODY_JSON not in names:
        for n in names:
            assert (out / n).read_bytes() == OLD.get(n), f"{n} written by a failed run"
        return "none"
    if (out / BODY_JSON).read_bytes() == OLD[BODY_JSON]:
        for n in names:
            assert (out / n).read_bytes() == OLD.get(n), f"{n} mixed into the old set"
        return "old"
    doc = json.loads((out / BODY_JSON).read_text())
    assert doc["schema"] == "o3dbody.body/1"
    listed = set(doc["files"].values())
    assert {"clean.ply", "skeleton.ply", "sweep.ply", "wireframe.ply"} <= listed
    for n in listed:
        assert (out / n).is_file() and (out / n).read_bytes() != OLD.get(n), n
    for n in names - listed - {BODY_JSON}:
        assert (out / n).read_bytes() == OLD.get(n), n
    return "new"


def _sigint_default():
    # A test run in the background of a shell ignores SIGINT, and so would
    # the child (o3dbody keeps an inherited SIG_IGN, as Python does).
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start_run(body_ply: Path, out: Path, *extra, command=None,
              sigint=_sigint_default) -> subprocess.Popen:
    cmd = command or [sys.executable, "-m", "o3dbody"]
    return subprocess.Popen([*cmd, "run", str(body_ply), "--out", str(out), "--quiet", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                            preexec_fn=sigint)


def wait_for_temporary(proc: subprocess.Popen, out: Path, timeout: float = 60.0) -> bool:
    """Poll until the run has a temporary in ``out`` (it is writing); False
    if it ended first."""
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end and proc.poll() is None:
        if temporaries(out):
            return True
        time.sleep(0.0005)
    return False


# --------------------------------------------------- 1. --up -x, --front -z

@pytest.mark.parametrize("argv, joined", [
    (["run", "a.ply", "--up", "-x"], ["run", "a.ply", "--up=-x"]),
    (["run", "a.ply", "--front", "-z", "--up", "y"], ["run", "a.ply", "--front=-z", "--up", "y"]),
    (["render", "a.ply", "--fr", "-Y"], ["render", "a.ply", "--fr=-Y"]),
    (["run", "a.ply", "--up", "auto"], ["run", "a.ply", "--up", "auto"]),
    (["run", "a.ply", "--up", "-w"], ["run", "a.ply", "--up", "-w"]),
    (["run", "a.ply", "--up"], ["run", "a.ply", "--up"]),
    (["run", "a.ply", "--units", "-x"], ["run", "a.ply", "--units", "-x"]),
    (["run", "--", "--up", "-x"], ["run", "--", "--up", "-x"]),
])
def test_join_axis_values(argv, joined):
    assert join_axis_values(argv) == joined


@pytest.mark.parametrize("command", ["run", "view", "render"])
def test_space_form_parses_as_equals_form(command):
    extra = ["--png", "b.png"] if command == "render" else []
    parser = build_parser()
    spaced = parser.parse_args(join_axis_values([command, "a.ply", "--up", "-x", "--front", "-z",
                                                 *extra]))
    equals = parser.parse_args([command, "a.ply", "--up=-x", "--front=-z", *extra])
    assert (spaced.up, spaced.front) == ("-x", "-z")
    assert vars(spaced) == vars(equals)


@pytest.mark.parametrize("argv", [["--up", "-w"], ["--up", "-X"], ["--front", "-q"], ["--up"],
                                  ["--up", "--front", "-z"], ["--front", "up"]])
def test_bad_axis_is_one_line_exit_2(capsys, argv):
    with pytest.raises(SystemExit) as e:
        main(["run", "a.ply", *argv])
    assert e.value.code == 2
    assert "--up" in one_line(capsys.readouterr().err) or "--front" in argv


def test_up_minus_x_front_minus_z_end_to_end(tmp_path, capsys):
    """A body whose head points to -x and face to -z, the options typed as a
    user types them (a real process, real sys.argv), gives what the '='
    form gives in-process."""
    v, t, _ = load_body("f_avg")
    # paper X (left) -> -y, Y (up) -> -x, Z (front) -> -z: a rotation (det +1)
    rot = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    src = tmp_path / "turned.ply"
    write_ply(src, v @ rot.T, t)
    proc = subprocess.run([sys.executable, "-m", "o3dbody", "run", str(src), "--out",
                           str(tmp_path / "spaced"), "--up", "-x", "--front", "-z", "--quiet"],
                          capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == "" and proc.stdout == ""
    code, _, err = run_cli(capsys, "run", src, "--out", tmp_path / "equals", "--up=-x",
                           "--front=-z", "--quiet")
    assert code == 0, err
    spaced = json.loads((tmp_path / "spaced" / BODY_JSON).read_text())
    equals = json.loads((tmp_path / "equals" / BODY_JSON).read_text())
    assert np.allclose(spaced["frame"]["up"], [-1, 0, 0], atol=1e-6)
    assert np.allclose(spaced["frame"]["front"], [0, 0, -1], atol=1e-6)
    assert spaced["joints"] == equals["joints"]
    assert spaced["landmarks"] == equals["landmarks"]


# ------------------------------------------- 2. a failed run writes nothing

def test_target_that_is_a_folder_fails_before_anything_is_written(tmp_path, capsys, body_ply):
    out = tmp_path / "out"
    write_old_set(out)
    (out / "sweep.ply").mkdir()
    t = time.perf_counter()
    code, stdout, err = run_cli(capsys, "run", body_ply, "--out", out)
    assert code == 8
    assert "sweep.ply" in one_line(err) and "folder" in err
    assert time.perf_counter() - t < 1.0  # before the pipeline
    assert stdout == ""
    # the stale body.json is gone, nothing new was written, no temporaries
    assert sorted(os.listdir(out)) == ["clean.ply", "sweep.ply"]
    assert (out / "clean.ply").read_bytes() == OLD["clean.ply"]


@pytest.mark.parametrize("kind", ["out_is_file", "under_a_file", "body_json_is_folder"])
def test_unusable_out_is_exit_8(tmp_path, capsys, body_ply, kind):
    out = tmp_path / "out"
    if kind == "out_is_file":
        out.write_text("x")
    elif kind == "under_a_file":
        (tmp_path / "f").write_text("x")
        out = tmp_path / "f" / "out"
    else:
        (out / BODY_JSON).mkdir(parents=True)
    code, _, err = run_cli(capsys, "run", body_ply, "--out", out)
    assert code == 8, err
    one_line(err)
    assert not (tmp_path / "f" / "out").exists()
    if out.is_dir():
        assert os.listdir(out) == [BODY_JSON]


def _as_nobody(argv: list[str], cwd: Path) -> subprocess.CompletedProcess:
    """The command as an unprivileged user (root writes anywhere)."""
    prefix = []
    if os.geteuid() == 0:
        setpriv = shutil.which("setpriv")
        if setpriv is None:
            pytest.skip("running as root without setpriv: cannot drop privileges")
        prefix = [setpriv, "--reuid=65534", "--regid=65534", "--clear-groups"]
    return subprocess.run([*prefix, sys.executable, "-m", "o3dbody", *argv], capture_output=True,
                          text=True, cwd=ROOT, env={**os.environ, "HOME": str(cwd)})


@pytest.mark.parametrize("kind", ["folder_read_only", "target_read_only"])
def test_unwritable_out_is_exit_8_before_the_pipeline(body_ply, kind):
    base = Path(tempfile.mkdtemp(prefix="o3dbody-ro-", dir="/tmp"))
    try:
        base.chmod(0o777)
        src = Path(shutil.copy(body_ply, base / "body.ply"))
        src.chmod(0o644)
        out = base / "out"
        out.mkdir()
        (out / "sweep.ply").write_bytes(b"old sweep")
        if kind == "folder_read_only":
            out.chmod(0o555)
        else:
            out.chmod(0o777)
            (out / "sweep.ply").chmod(0o444)
        t = time.perf_counter()
        proc = _as_nobody(["run", str(src), "--out", str(out)], base)
        assert proc.returncode == 8, proc.stderr
        assert time.perf_counter() - t < 10.0  # refused before the pipeline
        line = one_line(proc.stderr)
        assert ("permission denied" in line) if kind == "folder_read_only" else ("read-only" in line)
        assert sorted(os.listdir(out)) == ["sweep.ply"]
        assert (out / "sweep.ply").read_bytes() == b"old sweep"
    finally:
        for p in (base / "out", base / "out" / "sweep.ply"):
            if p.exists():
                p.chmod(0o755)
        shutil.rmtree(base)


def test_orphan_temporaries_removed_live_ones_kept(tmp_path):
    live = subprocess.Popen(["sleep", "30"])
    try:
        names = {"dead": f"{TMP_PREFIX}{DEAD_PID}-abc-clean.ply",
                 "unnamed": f"{TMP_PREFIX}junk",
                 "mine": f"{TMP_PREFIX}{os.getpid()}-abc-sweep.ply",
                 "live": f"{TMP_PREFIX}{live.pid}-abc-body.json",
                 "user": "notes.txt"}
        for n in names.values():
            (tmp_path / n).write_text("x")
        removed = {p.name for p in remove_temporaries(tmp_path)}
        assert removed == {names["dead"], names["unnamed"], names["mine"]}
        assert sorted(os.listdir(tmp_path)) == sorted([names["live"], names["user"]])
        assert remove_temporaries(tmp_path / "missing") == []
    finally:
        live.kill()
        live.wait()


@pytest.mark.parametrize("failure", [KeyboardInterrupt, Terminated, OutputError, OSError])
def test_write_bundle_cut_short_leaves_the_old_set(tmp_path, result, failure):
    """A writer failing (or a signal arriving) after the other files are
    written: the folder is the old complete set, byte for byte, and no
    temporary is left."""
    out = tmp_path / "out"
    write_old_set(out)
    seen = []

    def boom(res, path):
        seen.append(sorted(os.listdir(out)))
        raise failure(28, "No space left on device") if failure is OSError else failure("cut")

    load_exporters()                      # the exporters' writers first, zz the last
    register_writer("zz_test_failure", "zz.ply")(boom)
    writers = [w for w in WRITERS.values() if w.wanted(result)]
    try:
        with pytest.raises(OutputError if failure is OSError else failure):
            write_bundle(result, out)
    finally:
        del WRITERS["zz_test_failure"]
        result.files.pop("zz_test_failure", None)
    # every wanted file (the four, the exporters', zz) was written as a temporary, none in place
    assert len([n for n in seen[0] if n.startswith(TMP_PREFIX)]) == len(writers)
    assert folder_state(out) == "old"
    assert sorted(os.listdir(out)) == sorted(OLD)


def test_signal_during_the_commit_waits_for_it(tmp_path, result, monkeypatch):
    """SIGINT in the middle of the renames: the commit completes (a complete
    new set), then the interrupt is delivered."""
    out = tmp_path / "out"
    write_old_set(out)
    real_replace = os.replace
    calls = []

    def replace(src, dst):
        calls.append(Path(dst).name)
        if len(calls) == 2:
            signal.raise_signal(signal.SIGINT)
        real_replace(src, dst)

    monkeypatch.setattr(os, "replace", replace)
    with pytest.raises(KeyboardInterrupt):
        write_bundle(result, out)
    load_exporters()
    wanted = [w for w in WRITERS.values() if w.wanted(result)]       # the four and the exporters'
    assert calls[-1] == BODY_JSON and len(calls) == len(wanted) + 1
    assert folder_state(out) == "new"


def test_help_lists_signal_exit_codes(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    assert "  130  interrupted" in out and "  143  terminated" in out
    assert {130, 143} <= set(EXIT_CODES)


# ------------------------------------------------------------- 3. signals

#: Fixed delays after the process starts: imports (up to ~0.7 s), Open3D's
#: import and the pipeline (~0.7-2 s), the end of the run and its writing
#: (a run takes ~2.3 s here). Python's own start-up, before any o3dbody
#: code runs (~25-50 ms), is out of reach (docs/bad-input.md).
DELAYS = (0.1, 0.3, 0.6, 1.0, 1.5, 2.0)

#: No run finishes this early, however fast the machine: the imports alone
#: take longer.
SURELY_RUNNING = 0.6


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["INT", "TERM"])
@pytest.mark.parametrize("delay", DELAYS)
def test_signal_at_any_time(tmp_path, body_ply, signum, delay):
    out = tmp_path / "out"
    write_old_set(out)
    proc = start_run(body_ply, out)
    time.sleep(delay)
    proc.send_signal(signum)
    stdout, err = proc.communicate(timeout=60)
    code, line = ENDS[signum]
    state = folder_state(out)
    if proc.returncode == 0 and delay > SURELY_RUNNING:  # it had finished
        assert err == "" and state == "new"
    else:
        assert proc.returncode == code, err
        assert err == line, err
        assert state in ("old", "none", "new")


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["INT", "TERM"])
def test_signal_while_writing(tmp_path, body_ply, signum):
    """The signal lands while the files are being written (the moment the
    first temporary appears): no half set, no temporary left."""
    out = tmp_path / "out"
    write_old_set(out)
    proc = start_run(body_ply, out)
    assert wait_for_temporary(proc, out), proc.communicate()
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=60)
    code, line = ENDS[signum]
    assert proc.returncode in (code, 0), err
    assert err == ("" if proc.returncode == 0 else line)
    # the stale body.json went when the run started; the commit is all or nothing
    assert folder_state(out) in ("none", "new")


def test_console_script_and_python_options(tmp_path, body_ply):
    script = Path(sys.executable).parent / "o3dbody"
    commands = [[sys.executable, "-X", "utf8", "-Bm", "o3dbody"]]
    if script.exists():
        commands.append([str(script)])
    for i, command in enumerate(commands):
        out = tmp_path / f"out{i}"
        proc = start_run(body_ply, out, command=command)
        time.sleep(0.3)  # during the imports
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        assert (proc.returncode, err) == ENDS[signal.SIGINT], (command, err)
        assert folder_state(out) == "none"


def test_an_ignored_sigint_stays_ignored(tmp_path, body_ply):
    """A background job of a non-interactive shell ignores SIGINT; the
    command keeps that, as Python does, and runs to the end."""
    out = tmp_path / "out"
    proc = start_run(body_ply, out, sigint=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    time.sleep(0.3)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert (proc.returncode, err) == (0, "")
    assert folder_state(out) == "new"


def test_importing_the_library_changes_no_handler():
    code = ("import signal, o3dbody; "
            "print(signal.getsignal(signal.SIGINT) is signal.default_int_handler, "
            "signal.getsignal(signal.SIGTERM) == signal.SIG_DFL)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                         check=True).stdout
    assert out.split() == ["True", "True"]


@pytest.mark.parametrize("when", ["writing", 0.8, 1.8])
def test_sigkill_then_a_fresh_run_is_clean(tmp_path, capsys, body_ply, when):
    """SIGKILL cannot be caught: the killed run may leave temporaries (and no
    body.json: the stale one went first); the next run removes them and
    leaves the complete set."""
    out = tmp_path / "out"
    write_old_set(out)
    proc = start_run(body_ply, out)
    if when == "writing":
        assert wait_for_temporary(proc, out)
    else:
        time.sleep(when)
    proc.kill()
    proc.communicate(timeout=60)
    if when == "writing":
        assert temporaries(out), "the killed run left no orphan to clean"
    if (out / BODY_JSON).exists():  # killed before it started, or it had finished
        assert (out / BODY_JSON).read_bytes() == OLD[BODY_JSON] or proc.returncode == 0
    code, _, err = run_cli(capsys, "run", body_ply, "--out", out, "--quiet")
    assert code == 0, err
    assert folder_state(out) == "new"
