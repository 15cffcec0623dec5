"""Results are never half written or mixed (issue 15): an unwritable ``--out`` is bad input
before any work, a folder in use by another run is refused, every file is written whole (a
full disk, Ctrl-C twice while writing), summary.json is always valid JSON with ``complete``
and, on failure, ``error``, and SIGTERM stops a run as Ctrl-C does, removing the FMUs'
temporary folders."""
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from orchestrator.results import figures
from orchestrator.cli import main
from orchestrator.safety.errors import BadInput
from orchestrator.safety.folders import LOCK_NAME, claimed
from tests.conftest import SWEEP

REPO = Path(__file__).resolve().parents[2]
FMU_DIR = REPO / "fmus" / "dist"
SIMULATE = f"""[scenario]
kind = "simulate"
name = "short"
[delta_T]
profile = "paper"
[simulation]
orbits = {{orbits}}
fmu_dir = "{FMU_DIR}"
"""
PNG = b"\x89PNG\r\n\x1a\n"


def _env(tmp: Path) -> dict:
    return os.environ | {"OPENBLAS_NUM_THREADS": "1", "TMPDIR": str(tmp)}


def _no_parts(folder: Path) -> None:
    parts = [p.name for p in folder.rglob("*.part")]
    assert not parts, f"temporary files left: {parts}"


def test_out_empty_is_bad_input_and_spares_the_current_folder(small, capsys):
    """``--out ''`` wrote into the current folder and deleted a summary.json there."""
    (small.parent / "summary.json").write_text('{"mine": true}')
    with pytest.raises(SystemExit) as exit_:
        main(["run", str(small), "--out", ""])
    assert exit_.value.code == 2
    assert "'' is not a folder name" in capsys.readouterr().err
    assert json.loads((small.parent / "summary.json").read_text()) == {"mine": True}


@pytest.mark.parametrize("out, words", [
    ("afile/sub", ("--out afile/sub", "lies under the file afile")),
    ("afile", ("--out afile", "exists and is not a folder")),
    ("/proc/ssps_results", ("cannot write in /proc",)),
    ("x" * 300 + "/sub", ("longer than 255 bytes",)),
])
def test_an_unwritable_out_is_bad_input(small, capsys, out, words):
    (small.parent / "afile").write_text("a file")
    assert main(["run", str(small), "--out", out]) == 2
    message = capsys.readouterr().err
    for word in words:
        assert word in message, message
    assert sorted(p.name for p in small.parent.iterdir()) == ["afile", "small.toml"]


def test_an_unwritable_out_is_refused_before_any_fmu_is_built(tmp_path, capsys):
    """Checked right after the scenario, before the FMUs are built or loaded."""
    (tmp_path / "afile").write_text("a file")
    scenario = tmp_path / "sim.toml"
    fmus = tmp_path / "fmus"
    scenario.write_text(SIMULATE.format(orbits=0.01).replace(str(FMU_DIR), str(fmus)))
    assert main(["run", str(scenario), "--out", str(tmp_path / "afile" / "out")]) == 2
    assert "lies under the file" in capsys.readouterr().err
    assert not fmus.exists(), "no FMU may be built before the folder is known writable"


def _in_namespace(tmp_path, script: str) -> subprocess.CompletedProcess:
    """``sh -c script`` as root of a user and mount namespace of its own (unshare), where it
    may mount a tmpfs that vanishes with it; skipped where user namespaces are not allowed."""
    if shutil.which("unshare") is None or subprocess.run(
            ["unshare", "-rm", "true"], capture_output=True).returncode != 0:
        pytest.skip("unshare -rm (user namespaces) is not available here")
    (tmp_path / "tmp").mkdir(exist_ok=True)
    return subprocess.run(["unshare", "-rm", "sh", "-c", script], capture_output=True,
                          text=True, cwd=REPO, env=_env(tmp_path / "tmp"), timeout=600)


def test_an_out_on_a_read_only_mount_is_bad_input(small, tmp_path):
    mount = tmp_path / "ro"
    mount.mkdir()
    result = _in_namespace(tmp_path, f"mount -t tmpfs -o ro tmpfs {mount} && exec "
                           f"{sys.executable} -m orchestrator.cli run {small} "
                           f"--out {mount / 'out'}")
    assert result.returncode == 2, result.stderr[-2000:]
    assert "Read-only file system" in result.stderr, result.stderr


def test_a_folder_in_use_by_another_run_is_refused(small, capsys):
    """Two runs into one --out both exited 0, one's summary beside the other's timeseries."""
    out = small.parent / "shared"
    with claimed(out):
        (out / "summary.json").write_text('{"other": "run"}')
        assert main(["run", str(small), "--out", str(out)]) == 2
        assert f"in use by another run (pid {os.getpid()})" in capsys.readouterr().err
        assert json.loads((out / "summary.json").read_text()) == {"other": "run"}
    assert main(["run", str(small), "--out", str(out)]) == 0, "free again once released"
    assert not (out / LOCK_NAME).exists(), "the lock file goes with its run"


def _link_to_victim(path: Path) -> None:
    (path.parent.parent / "victim").write_text("precious")
    path.symlink_to(path.parent.parent / "victim")


@pytest.mark.parametrize("name, make, words", [
    (LOCK_NAME, _link_to_victim, "is a symbolic link"),
    (LOCK_NAME, os.mkfifo, "is a FIFO"),
    (LOCK_NAME, Path.mkdir, "is a folder"),
    ("summary.json", Path.mkdir, "summary.json is a folder"),
    ("timeseries.csv", os.mkfifo, "timeseries.csv is a FIFO"),
])
def test_a_lock_or_an_output_that_is_not_a_file_is_bad_input_before_the_work(
        small, capsys, name, make, words):
    """A ``.ssps.lock`` linked to another file was followed: the run truncated that file and
    wrote its pid there; a FIFO or a folder of that name, or a folder ``summary.json``, gave
    a traceback (the last after all the work). Each is bad input now, before anything is
    computed or written, and what the link points to is untouched."""
    out = small.parent / "out"
    out.mkdir()
    make(out / name)
    assert main(["run", str(small), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err, err
    assert sorted(p.name for p in out.iterdir()) == [name], "nothing written"
    if (small.parent / "victim").exists():
        assert (small.parent / "victim").read_text() == "precious"


def test_the_lock_is_opened_without_following_a_link_made_after_the_check(small):
    """The link may appear between the folder's check and the lock: ``claimed`` itself
    refuses it."""
    out = small.parent / "out"
    out.mkdir()
    _link_to_victim(out / LOCK_NAME)
    with pytest.raises(BadInput, match="is a symbolic link"):
        with claimed(out):
            pass
    assert (small.parent / "victim").read_text() == "precious"


def test_every_summary_says_whether_the_run_is_complete(small):
    assert main(["run", str(small)]) == 0
    summary = json.loads((small.parent / "results" / "small" / "summary.json").read_text())
    assert summary["complete"] is True and "error" not in summary
    assert main(["run", str(small), "--set", "tethers.diameter=1e-5"]) == 1
    summary = json.loads((small.parent / "results" / "small" / "summary.json").read_text())
    assert summary["complete"] is False and summary["error"].startswith("no stable")


def test_ctrl_c_twice_while_writing_keeps_every_file_whole(small, monkeypatch):
    """Two SIGINTs arrive while the figures are drawn: the writing finishes, summary.json
    says the run was stopped (it had no ``complete`` and there were no figures), exit 130."""
    draw = figures.tension_map

    def interrupted(*args, **kwargs):
        os.kill(os.getpid(), signal.SIGINT)
        os.kill(os.getpid(), signal.SIGINT)
        draw(*args, **kwargs)

    monkeypatch.setattr(figures, "tension_map", interrupted)
    assert main(["run", str(small)]) == 130
    folder = small.parent / "results" / "small"
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["complete"] is False and "interrupted" in summary["error"]
    for name in ("deformation.png", "tension.png"):
        assert (folder / name).read_bytes().startswith(PNG), name
    assert (folder / "equilibrium_nodes.csv").read_text().count("\n") == 1 + 5 * 4
    _no_parts(folder)


def test_a_full_disk_leaves_whole_files_and_a_summary_with_the_error(tmp_path):
    """On a full disk summary.json was left at 0 bytes beside a truncated timeseries.csv.
    Here the results go to a 64 KiB tmpfs, where the 114 steps of timeseries (~110 kB) do not
    fit: the table is not there at all, and summary.json is valid JSON naming the error."""
    scenario = tmp_path / "sim.toml"
    scenario.write_text(SIMULATE.format(orbits=0.1))
    disk, copy = tmp_path / "disk", tmp_path / "copy"
    disk.mkdir()
    result = _in_namespace(tmp_path, f"mount -t tmpfs -o size=64k tmpfs {disk} && "
                           f"{sys.executable} -m orchestrator.cli run {scenario} --out "
                           f"{disk / 'out'}; status=$?; cp -a {disk} {copy}; exit $status")
    assert result.returncode == 1, result.stderr[-2000:]
    files = sorted(p.name for p in (copy / "out").iterdir())
    assert "timeseries.csv" not in files and not any(".part" in f for f in files), files
    summary = json.loads((copy / "out" / "summary.json").read_text())
    assert summary["complete"] is False
    assert "No space left on device" in summary["error"], summary["error"]
    assert list((tmp_path / "tmp").iterdir()) == [], "the FMUs' folders are removed"


def _stopped_run(tmp_path, signals):
    """(exit status, stderr, summary) of a 5-orbit run as a command, sent each of
    ``signals`` ((signal, pause before it [s]), …) once stepping has begun; the FMUs'
    temporary folders in ``tmp_path/tmp``, checked to exist while it runs."""
    scenario = tmp_path / "sim.toml"
    scenario.write_text(SIMULATE.format(orbits=5))
    out, tmp = tmp_path / "out", tmp_path / "tmp"
    tmp.mkdir()
    process = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", "run", str(scenario),
                                "--out", str(out)], stderr=subprocess.PIPE, text=True,
                               cwd=REPO, env=_env(tmp))
    seen, deadline = "", time.monotonic() + 300
    while time.monotonic() < deadline and not any(        # stepping has begun
            float(x) > 0.05 for x in re.findall(r"(\d+\.\d+) orbits", seen)):
        seen += process.stderr.read(1)
    assert list(tmp.iterdir()), "the FMUs are extracted while the run goes"
    for number, pause in signals:
        time.sleep(pause)
        process.send_signal(number)
    status = process.wait(timeout=120)
    err = seen + process.stderr.read()
    return status, err, json.loads((out / "summary.json").read_text())


def _assert_stopped_with_its_steps(tmp_path, status, err, summary):
    out = tmp_path / "out"
    assert status == 130, err[-2000:]
    assert summary["complete"] is False and summary["simulate"]["complete"] is False
    assert 0 < summary["simulate"]["steps"] < 5 * 1135
    assert (out / "timeseries.csv").read_text().count("\n") == summary["simulate"]["steps"] + 2
    assert list((tmp_path / "tmp").iterdir()) == [], "the FMUs' temporary folders are removed"
    _no_parts(out)


def test_sigterm_stops_a_run_like_ctrl_c_and_removes_the_fmu_folders(tmp_path):
    """SIGTERM kept nothing and leaked the FMUs' temporary folders."""
    _assert_stopped_with_its_steps(tmp_path, *_stopped_run(tmp_path, [(signal.SIGTERM, 0.0)]))


def test_a_second_ctrl_c_while_the_results_are_written_keeps_the_summary(tmp_path):
    """The first Ctrl-C stops the run at a step; a second one 0.3 s later, while the files are
    written (about a second), waits for them and must not cost summary.json its
    ``simulate`` entry (it did: the summary was built after the files)."""
    _assert_stopped_with_its_steps(
        tmp_path, *_stopped_run(tmp_path, [(signal.SIGINT, 0.0), (signal.SIGINT, 0.3)]))




@pytest.mark.parametrize("text, inodes, missing", [
    (None, 6, "tension.png"),                  # an equilibrium: csv, two figures, summary
    (SWEEP, 5, "sweep.png"),                   # a sweep: csv, figure, summary
])
def test_a_disk_full_at_the_end_still_leaves_a_summary(small, tmp_path, text, inodes,
                                                       missing):
    """A tmpfs of so few inodes that the last figure finds none: the summary, written to a
    new file and renamed, found none either and was not there at all. Its reserve, made
    before the work, now takes it in place, with ``complete: false`` and the error."""
    scenario = small
    if text:
        scenario = small.parent / "sw.toml"
        scenario.write_text(text)
    disk, copy = tmp_path / "disk", tmp_path / "copy"
    disk.mkdir()
    result = _in_namespace(tmp_path, f"mount -t tmpfs -o size=4m,nr_inodes={inodes} tmpfs "
                           f"{disk} && {sys.executable} -m orchestrator.cli run {scenario} "
                           f"--out {disk / 'out'} --scheduler none; status=$?; "
                           f"cp -a {disk} {copy}; exit $status")
    assert result.returncode == 1, result.stderr[-2000:]
    assert "Traceback" not in result.stderr, result.stderr
    files = sorted(p.name for p in (copy / "out").iterdir())
    assert missing not in files and "summary.json" in files, files
    summary = json.loads((copy / "out" / "summary.json").read_text())
    assert summary["complete"] is False
    assert f"No space left on device: '{disk / 'out' / missing}'" in summary["error"], summary
    _no_parts(copy / "out")


def _file_size_limit(limit: int):
    import resource

    return lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))


def _limited_env(tmp: Path) -> dict:
    """``_env`` for a process under ``_file_size_limit``, writing no bytecode: Python writes a
    .pyc cut at the limit without an error (one write, its short count unchecked), which every
    later import of that module then fails on ("marshal data too short")."""
    return _env(tmp) | {"PYTHONDONTWRITEBYTECODE": "1"}


def test_a_file_size_limit_still_leaves_a_summary(small):
    """``ulimit -f 1``: no file over 1 KiB, so no summary (2.5 kB) was left at all. The
    reserve is made at the limit and the summary's head with the error written into it."""
    out = small.parent / "out"
    result = subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", str(small),
                             "--out", str(out)], capture_output=True, text=True, cwd=REPO,
                            env=_limited_env(small.parent), preexec_fn=_file_size_limit(1024),
                            timeout=600)
    assert result.returncode == 1, result.stderr[-2000:]
    assert "Traceback" not in result.stderr, result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and "File too large" in summary["error"], summary
    assert summary["scenario"]["name"] == "small" and "did not fit" in summary["cut"]


def test_a_file_size_limit_while_extracting_is_a_failure_of_the_machine(tmp_path):
    """An SSP archive's member over ``ulimit -f`` was reported as bad input (exit 2): the
    archive is fine, the machine is not (exit 1), and the message says so."""
    import zipfile

    archive = tmp_path / "big.ssp"
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("SystemStructure.ssd", "<x/>" + " " * 20_000)
    result = subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", str(archive),
                             "--out", str(tmp_path / "out")], capture_output=True, text=True,
                            cwd=REPO, env=_limited_env(tmp_path), preexec_fn=_file_size_limit(8192),
                            timeout=600)
    assert result.returncode == 1, result.stderr[-2000:]
    assert "File too large" in result.stderr and "file size limit (ulimit -f)" in \
        result.stderr and "Traceback" not in result.stderr, result.stderr
    assert not (tmp_path / "out").exists()


SUN_PINNED = REPO / "scenarios" / "sun" / "leo_pinned.toml"
# the Thermal's periodic start at 100 core slices and 60 ms sub-steps: ~50 s an orbit of
# shooting, several orbits (within the caps: caps.thermal_complaint)
SLOW_START = ["simulation.orbits=0.01", "heat_balance.core_layers=100",
              "heat_balance.max_substep=0.06", f"simulation.fmu_dir='{FMU_DIR}'"]


@pytest.mark.parametrize("signals", [[(signal.SIGTERM, 0.0)],
                                     [(signal.SIGINT, 0.0), (signal.SIGINT, 0.05)]],
                         ids=["sigterm", "ctrl_c_twice"])
def test_a_long_initialisation_shows_itself_and_stops_at_a_signal(tmp_path, signals):
    """SIGINT or SIGTERM during the Thermal's long start was ignored for minutes with nothing
    shown (the flag waited for the first step), and a second one took pythonfmu's fatal
    path: a SIGSEGV. The start shows itself after a few seconds; a signal then stops it at
    once (exit 130, the summary incomplete, the FMUs' folders removed), two as well."""
    out, tmp = tmp_path / "out", tmp_path / "tmp"
    tmp.mkdir()
    process = subprocess.Popen(
        [sys.executable, "-m", "orchestrator.cli", "run", str(SUN_PINNED), "--out", str(out),
         *[x for s in SLOW_START for x in ("--set", s)]],
        stderr=subprocess.PIPE, text=True, cwd=REPO, env=_env(tmp))
    seen, deadline = "", time.monotonic() + 600
    shown = re.compile(r"initialising the system, \d+ s \(Ctrl-C stops it\)")
    while not shown.search(seen) and time.monotonic() < deadline and process.poll() is None:
        seen += process.stderr.read(1)
    assert shown.search(seen), f"the start shows itself: {seen[-2000:]}"
    for number, pause in signals:
        time.sleep(pause)
        process.send_signal(number)
    status = process.wait(timeout=120)        # the old code went on for minutes
    err = seen + process.stderr.read()
    assert status == 130, err[-2000:]
    assert "Traceback" not in err, err[-2000:]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False
    assert list(tmp.iterdir()) == [], "the FMUs' temporary folders are removed"
