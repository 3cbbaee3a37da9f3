"""Interruptions: SIGTERM and SIGINT end the command line with one line and a documented exit
code, leave no temporary file, and the temporary files of killed writers are cleaned up.

The subprocess tests wait until the command line has installed its SIGTERM handler (read from
``/proc/PID/status``, Linux only) before signalling it, so they test the run, not the import.
"""

from __future__ import annotations

import contextlib
import importlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact import files, io
from vibroimpact.cli.common import Command

cli_main = importlib.import_module("vibroimpact.cli.main")  # the package exports main()

linux_only = pytest.mark.skipif(
    not Path("/proc/self/status").exists(), reason="reads signal masks from /proc"
)


def _env() -> dict[str, str]:
    src = str(Path(__file__).resolve().parents[2] / "src")
    return dict(os.environ, PYTHONPATH=src + os.pathsep + os.environ.get("PYTHONPATH", ""))


def _catches(pid: int, sig: int) -> bool:
    """Whether process ``pid`` has a handler installed for ``sig`` (SigCgt in /proc)."""
    try:
        text = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    mask = next(int(ln.split()[1], 16) for ln in text.splitlines() if ln.startswith("SigCgt:"))
    return bool(mask >> (sig - 1) & 1)


def _start(args: list[str], cwd: Path, timeout: float = 120.0) -> subprocess.Popen:
    """Start ``python -m vibroimpact ARGS`` and return once it catches SIGTERM (main runs)."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "vibroimpact", *args],
        cwd=cwd,
        env=_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    t0 = time.monotonic()
    while not _catches(proc.pid, signal.SIGTERM):
        if proc.poll() is not None:
            raise AssertionError(f"the CLI ended early: {proc.communicate()}")
        if time.monotonic() - t0 > timeout:
            _kill_tree(proc)
            raise AssertionError("the CLI never installed its SIGTERM handler")
        time.sleep(0.02)
    return proc


def _kill_tree(proc: subprocess.Popen) -> None:
    """SIGKILL ``proc`` and its children (what a failed test leaves running)."""
    for pid in _children(proc.pid):
        with contextlib.suppress(OSError):
            os.kill(pid, signal.SIGKILL)
    proc.kill()
    proc.communicate()


@pytest.fixture
def started():
    """Start CLI subprocesses with :func:`_start`; whatever still runs at the end is killed."""
    procs = []

    def start(args, cwd):
        procs.append(_start(args, cwd))
        return procs[-1]

    yield start
    for proc in procs:
        if proc.poll() is None:
            _kill_tree(proc)


def _children(pid: int) -> list[int]:
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(d.name))
    return out


def _running_not_zombie(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@linux_only
@pytest.mark.parametrize(
    "engine_args",
    [
        pytest.param(["--loop", "supervised"], id="python-engine"),
        pytest.param([], id="compiled-engine"),
    ],
)
def test_sigterm_during_simulate(tmp_path, engine_args, started):
    """SIGTERM mid-run: exit code 143 (128 + 15), one line on stderr, nothing written.

    The run is far longer than the test waits (1e5 s of model time: minutes in the Python
    engine, ~10 s compiled), so the signal lands inside it; with the compiled engine it takes
    effect when the kernel returns to Python.
    """
    proc = started(
        ["simulate", "--preset", "paper-1dof", "--t-end", "1e5", "--out", "run.nc", *engine_args],
        tmp_path,
    )
    time.sleep(0.5)
    assert proc.poll() is None, "the run ended before the signal"
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, (proc.returncode, err)
    assert err.splitlines() == ["vibroimpact: terminated (SIGTERM)"], err
    assert out == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == []


@linux_only
def test_sigterm_during_sweep_leaves_no_worker(tmp_path, started):
    """SIGTERM to a sweep on two local workers: exit 143, one line, its workers gone, no file."""
    proc = started(
        [
            "sweep",
            "--preset",
            "paper-1dof",
            "--param",
            "omega_ratio=0.9:1.1:40",
            "--transient-periods",
            "3000",
            "--workers",
            "2",
            "--out",
            "sweep.nc",
        ],
        tmp_path,
    )
    t0 = time.monotonic()
    while len(_children(proc.pid)) < 2 and time.monotonic() - t0 < 60:
        time.sleep(0.05)
    workers = _children(proc.pid)
    assert workers, "the sweep started no worker"
    time.sleep(0.5)
    proc.send_signal(signal.SIGTERM)
    try:
        out, err = proc.communicate(timeout=120)
    finally:
        t0 = time.monotonic()  # helper processes may take a moment to see their parent gone
        while any(map(_running_not_zombie, workers)) and time.monotonic() - t0 < 10:
            time.sleep(0.05)
        alive = [pid for pid in workers if _running_not_zombie(pid)]
        for pid in alive:  # orphans would hold the pipes open: do not leave them behind
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)
    assert alive == [], "orphaned workers"
    assert proc.returncode == 143, (proc.returncode, err)
    assert err.splitlines() == ["vibroimpact: terminated (SIGTERM)"], err
    assert not (tmp_path / "sweep.nc").exists()
    assert not [p for p in tmp_path.rglob("*") if ".tmp" in p.name]


class _SignalsInItsDel:
    """Sends ``signum`` to this process from its ``__del__`` and waits there for the handler.

    The handler then raises inside ``__del__``, where Python cannot propagate an exception
    (it prints "Exception ignored in ..."): what happened in CI when a SIGTERM landed in an
    import's module-lock weakref callback, and the run went on, wrote its file and exited 0.
    """

    def __init__(self, signum: int) -> None:
        self.signum = signum

    def __del__(self) -> None:
        os.kill(os.getpid(), self.signum)
        for _ in range(100):
            time.sleep(0.001)


def _wait_for_signal(seconds: float = 5.0) -> None:
    t0 = time.monotonic()
    while time.monotonic() - t0 < seconds:
        time.sleep(0.005)


@pytest.mark.parametrize(
    ("signum", "raised"),
    [(signal.SIGTERM, cli_main.Terminated), (signal.SIGINT, KeyboardInterrupt)],
    ids=["sigterm", "sigint"],
)
def test_a_signal_lost_in_a_callback_is_raised_again(signum, raised, capfd):
    """A handler's exception swallowed in a ``__del__`` is raised again in the main code, within
    the 5 s the test waits (it is re-sent after ~5 ms), and Python prints nothing about it."""
    with pytest.raises(raised), cli_main._sigterm_raises():
        obj = _SignalsInItsDel(signum)
        del obj
        _wait_for_signal()
    err = capfd.readouterr().err
    assert "Exception ignored" not in err, err


def test_a_lost_sigterm_ends_the_command_line_before_it_writes(tmp_path, monkeypatch, capsys):
    """The whole path through :func:`main`: a SIGTERM lost in a ``__del__`` during a command,
    which then runs on for up to 5 s and writes a file: exit 143, one line, no file."""
    out = tmp_path / "out.txt"

    def run(args):
        obj = _SignalsInItsDel(signal.SIGTERM)
        del obj
        _wait_for_signal()
        with files.atomic_path(out) as tmp:
            tmp.write_text("written")
        return 0

    cmd = Command("lose-a-signal", "test", lambda p: None, run)
    monkeypatch.setattr(cli_main, "COMMANDS", (cmd,))
    assert cli_main.main(["lose-a-signal"]) == cli_main.EXIT_SIGTERM
    assert capsys.readouterr().err.splitlines() == ["vibroimpact: terminated (SIGTERM)"]
    assert list(tmp_path.iterdir()) == []


def test_interrupt_during_a_write_waits_for_it(tmp_path, capfd, monkeypatch):
    """Ctrl-C arriving inside the NetCDF write: the write completes (a loadable file, no
    temporary file, nothing printed by the NetCDF library), then KeyboardInterrupt is raised."""
    import xarray as xr

    tr = vi.simulate(vi.preset("paper-1dof"), 5.0)
    real = xr.Dataset.to_netcdf

    def interrupted(self, *args, **kwargs):
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.05)  # the signal is pending here, as if it came mid-write
        return real(self, *args, **kwargs)

    monkeypatch.setattr(xr.Dataset, "to_netcdf", interrupted)
    with pytest.raises(KeyboardInterrupt):
        vi.save(tr, tmp_path / "run.nc")
    monkeypatch.undo()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.nc"]
    back = vi.load(tmp_path / "run.nc")
    assert np.array_equal(back.state(tr.t), tr.state(tr.t))
    # nothing from the NetCDF library's close (other threads of earlier tests, e.g. a Dask
    # cluster's logger, may write unrelated lines to this process's stderr meanwhile)
    err = capfd.readouterr().err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_stale_temporaries_are_removed_by_the_next_write(tmp_path):
    """Only our own stale names go: writer gone and older than this process."""
    dead, alive = _dead_pid(), os.getppid()
    old = files._STARTED - 3600.0
    names = {
        f".run.nc.{dead}.0badc0de.tmp.nc": False,  # killed writer: removed
        ".run.nc.0badc0de.tmp.nc": False,  # an older release's naming: removed
        f".run.nc.{alive}.0badc0de.tmp.nc": True,  # its writer still runs: kept
        f".run.nc.{dead}.0badc0de.tmp.csv": True,  # not our naming (suffix): kept
        ".run.nc.backup": True,  # not ours: kept
    }
    for name in names:
        (tmp_path / name).write_bytes(b"partial")
        os.utime(tmp_path / name, (old, old))
    recent = tmp_path / f".run.nc.{dead}.1badc0de.tmp.nc"  # newer than this process: kept
    recent.write_bytes(b"partial")
    vi.save(vi.simulate(vi.preset("paper-1dof"), 2.0), tmp_path / "run.nc")
    left = {p.name for p in tmp_path.iterdir()}
    assert left == {"run.nc", recent.name} | {n for n, keep in names.items() if keep}


@linux_only
def test_sigkill_mid_write_then_next_process_cleans(tmp_path):
    """A writer killed mid-write leaves its temporary file; the next process's write removes it."""
    writer = (
        "import sys, time\n"
        "from vibroimpact.io import atomic_path\n"
        "with atomic_path('run.nc') as tmp:\n"
        "    tmp.write_bytes(b'partial')\n"
        "    print('writing', flush=True)\n"
        "    time.sleep(600)\n"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", writer], cwd=tmp_path, env=_env(), stdout=subprocess.PIPE, text=True
    )
    assert proc.stdout.readline().strip() == "writing"
    proc.kill()
    proc.wait(timeout=30)
    left = [p.name for p in tmp_path.iterdir()]
    assert len(left) == 1 and left[0].startswith(".run.nc.") and left[0].endswith(".tmp.nc")
    # the next process starts a while later (its start time is known to ~1 s, from /proc)
    then = time.time() - 5.0
    os.utime(tmp_path / left[0], (then, then))
    nxt = subprocess.run(
        [sys.executable, "-m", "vibroimpact", "simulate", "--preset", "paper-1dof"]
        + ["--t-end", "2", "--out", "run.nc", "--json"],
        cwd=tmp_path,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert nxt.returncode == 0, nxt.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.nc"]


def test_interrupt_during_a_load_waits_for_it(tmp_path, capfd, monkeypatch):
    """Ctrl-C arriving while ``vi.load`` reads a file: KeyboardInterrupt only once the loader
    has finished (the file read and closed), nothing printed by the NetCDF library."""
    import xarray as xr

    path = vi.save(vi.simulate(vi.preset("paper-1dof"), 5.0), tmp_path / "run.nc")
    real_open, real_load = xr.open_dataset, io.load_trajectory
    finished = []

    def interrupted_open(*args, **kwargs):
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.05)  # the signal is pending here, as if it came mid-read
        return real_open(*args, **kwargs)

    def load_trajectory(p):
        monkeypatch.setattr(xr, "open_dataset", interrupted_open)
        out = real_load(p)
        finished.append(out)
        return out

    monkeypatch.setattr(io, "load_trajectory", load_trajectory)
    with pytest.raises(KeyboardInterrupt):
        vi.load(path)
    monkeypatch.undo()
    assert len(finished) == 1  # the interruption waited for the loader
    assert capfd.readouterr().err == ""
