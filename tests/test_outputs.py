"""Atomic output folders: what an interrupted or refused run leaves behind."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from hevsize import outputs
from hevsize.errors import InputError
from hevsize.outputs import MARKER, atomic_output_dir, check_output_dir


def test_the_working_folder_or_one_containing_it_is_never_an_output(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # `-o . --force` used to move the working folder away: "Device or resource busy" after
    # the whole run, and an empty `..old-*` folder left behind.
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    for target in (".", "", str(work), str(tmp_path)):
        with pytest.raises(InputError, match="working folder"):
            check_output_dir(target, force=True)
    check_output_dir("report", force=True)  # a folder of its own is fine
    assert sorted(p.name for p in tmp_path.iterdir()) == ["work"]


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="POSIX FIFOs")
def test_nothing_but_a_folder_is_ever_replaced(tmp_path: Path) -> None:
    # `evaluate -o /dev/null` passed the "is a file" check (a device is not a regular
    # file), and the swap moved the device aside and deleted it, leaving a folder named
    # /dev/null. A FIFO, and a symbolic link to one or to nowhere, stand in for the device.
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    (tmp_path / "link").symlink_to(fifo)
    (tmp_path / "dangling").symlink_to(tmp_path / "nowhere")
    for name in ("pipe", "link", "dangling"):
        target = tmp_path / name
        for force in (False, True):
            with (
                pytest.raises(InputError, match="exists and is not a folder"),
                atomic_output_dir(target, force=force) as staging,
            ):
                (staging / "summary.csv").write_text("x\n", encoding="utf-8")
    with pytest.raises(InputError, match="a parent of the folder is not a folder"):
        check_output_dir(fifo / "report", force=True)
    assert fifo.exists() and not fifo.is_dir() and not fifo.is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dangling", "link", "pipe"]


@pytest.mark.skipif(os.name != "posix", reason="POSIX modes")
def test_the_output_folder_gets_the_umask_mode(tmp_path: Path) -> None:
    # mkdtemp's 0700 stayed on the renamed folder: other users could not read a report
    # whose subfolders were 0755.
    old = os.umask(0o022)
    try:
        with atomic_output_dir(tmp_path / "report") as staging:
            (staging / "plots").mkdir()
        os.umask(0o027)
        with atomic_output_dir(tmp_path / "other") as staging:
            pass
    finally:
        os.umask(old)
    assert (tmp_path / "report").stat().st_mode & 0o777 == 0o755
    assert (tmp_path / "report" / "plots").stat().st_mode & 0o777 == 0o755
    assert (tmp_path / "other").stat().st_mode & 0o777 == 0o750


@pytest.mark.skipif(not hasattr(signal, "SIGTERM") or os.name != "posix", reason="POSIX")
def test_a_swallowed_sigterm_still_stops_the_output(tmp_path: Path) -> None:
    # A review's SIGHUP during plotting wrote a complete report and exited 0 (once in
    # ~40): raised during class creation, the SystemExit became a RuntimeError, which
    # matplotlib caught. Here a handler swallows it the same way.
    import time

    target = tmp_path / "report"
    with pytest.raises(SystemExit) as stop, atomic_output_dir(target) as staging:
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(1.0)
        except BaseException:  # swallowed, as the library did
            pass
        (staging / "summary.csv").write_text("x\n", encoding="utf-8")
    assert stop.value.code == 128 + signal.SIGTERM
    assert not target.exists() and list(tmp_path.iterdir()) == []


def test_a_link_to_a_folder_is_written_through(tmp_path: Path) -> None:
    # The swap replaced the link itself by a real folder and left the linked one empty.
    real = tmp_path / "real"
    real.mkdir()
    link = tmp_path / "link"
    link.symlink_to(real)
    with atomic_output_dir(link) as staging:
        (staging / "summary.csv").write_text("x\n", encoding="utf-8")
    assert link.is_symlink() and (real / "summary.csv").exists()


def test_sigterm_while_writing_removes_the_staging_folder(tmp_path: Path) -> None:
    # `timeout` sends SIGTERM: Python's default dies at once and left `.out.tmp-*` behind.
    script = (
        "import os, signal, sys, time\n"
        "from hevsize.outputs import atomic_output_dir\n"
        f"with atomic_output_dir({str(tmp_path / 'out')!r}) as staging:\n"
        "    (staging / 'part.csv').write_text('half')\n"
        "    os.kill(os.getpid(), signal.SIGTERM)\n"
        "    time.sleep(30)\n"
    )
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, timeout=60)
    assert run.returncode == 128 + signal.SIGTERM, run.stderr
    assert list(tmp_path.iterdir()) == []


def test_the_next_run_removes_what_a_killed_run_left(tmp_path: Path) -> None:
    # SIGKILL cannot be caught: its staging folder stays until the next run into the same
    # target, which removes it when its process is gone, and leaves a live run's alone.
    dead = tmp_path / ".out.tmp-999999999-abc"  # above any pid_max, so no such process
    live = tmp_path / f".out.tmp-{os.getpid()}-xyz"
    for folder in (dead, live):
        folder.mkdir()
        (folder / "part.csv").write_text("half")
    with atomic_output_dir(tmp_path / "out") as staging:
        (staging / "report.md").write_text("whole")
    assert sorted(p.name for p in tmp_path.iterdir()) == [live.name, "out"]
    assert (tmp_path / "out" / MARKER).exists()


def test_a_failed_swap_keeps_the_old_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = tmp_path / "out"
    with atomic_output_dir(target) as staging:
        (staging / "report.md").write_text("first")
    real_replace = os.replace
    calls: list[str] = []

    def failing(src: str | os.PathLike[str], dst: str | os.PathLike[str]) -> None:
        calls.append(str(src))
        if len(calls) == 2:  # the new folder into place
            raise OSError(16, "Device or resource busy")
        real_replace(src, dst)

    monkeypatch.setattr(outputs.os, "replace", failing)
    with pytest.raises(InputError, match="cannot write"), atomic_output_dir(target) as staging:
        (staging / "report.md").write_text("second")
    monkeypatch.setattr(outputs.os, "replace", real_replace)
    assert (target / "report.md").read_text() == "first"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_orphan_removal_matches_its_own_name_only_and_skips_what_is_no_pid(
    tmp_path: Path,
) -> None:
    # A glob of "out[1]" matched another target's ".out1.tmp-*" folders (and read a wrong
    # pid from them); a digit string beyond any pid made os.kill raise OverflowError.
    other = tmp_path / ".out1.tmp-999999999-abc"  # another target's, of a dead process
    huge = tmp_path / ".out[1].tmp-99999999999999999999-x"
    dead = tmp_path / ".out[1].tmp-999999999-y"
    for folder in (other, huge, dead):
        folder.mkdir()
    with atomic_output_dir(tmp_path / "out[1]") as staging:
        (staging / "report.md").write_text("whole")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([other.name, huge.name, "out[1]"])


def test_a_folder_holding_an_input_is_never_an_output(tmp_path: Path) -> None:
    # A review's `hevsize design inputs/x.yaml -o inputs --force` replaced the folder, and
    # with it the targets file and everything beside it, by the report.
    inputs = tmp_path / "inputs"
    inputs.mkdir()
    spec = inputs / "targets.yaml"
    spec.write_text("x: 1\n", encoding="utf-8")
    for target in (inputs, tmp_path):
        with pytest.raises(InputError, match="holds the input"):
            check_output_dir(target, force=True, inputs=[spec])
    check_output_dir(tmp_path / "report", force=True, inputs=[spec])
    assert spec.read_text(encoding="utf-8") == "x: 1\n"


def test_a_name_too_long_to_look_up_is_bad_input(tmp_path: Path) -> None:
    # `Path.is_file` raises ENAMETOOLONG on Python 3.11: it was an internal error, exit 3.
    with pytest.raises(InputError, match="cannot use as a folder"):
        check_output_dir(tmp_path / ("x" * 300), force=False)
