"""Writing an output folder atomically: nothing half-written is ever left in place.

Outputs are written into a temporary folder beside the target and moved into place with
one `os.replace` (atomic on POSIX within a file system). An interrupted run leaves at most
a ``.<name>.tmp-<pid>-*`` folder, never a partial target: SIGTERM and SIGHUP (what
``timeout`` and a closed terminal send) remove it like Ctrl-C does, and the next run into
the same target removes those of processes no longer alive (SIGKILL; POSIX only). A folder that
hevsize wrote carries a marker file; an existing target without it is not replaced unless
``force`` is given; the working folder, or a folder containing it, is never a target.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import tempfile
import threading
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from types import FrameType

from hevsize.errors import InputError, located

#: Marker file that identifies a folder written by hevsize.
MARKER = ".hevsize-output"


@contextmanager
def atomic_output_dir(target: str | Path, *, force: bool = False) -> Iterator[Path]:
    """Yield a fresh temporary folder; on success it replaces `target` in one move.

    Parameters
    ----------
    target
        The output folder to create or replace.
    force
        Replace an existing `target` even when hevsize did not write it.

    Raises
    ------
    InputError
        `target` exists, is not a folder written by hevsize, and `force` is false; or it
        is a file.
    """
    target = Path(target)
    check_output_dir(target, force=force)
    if target.is_symlink() and target.is_dir():
        # Write where the link points: the swap would replace the link itself by a folder
        # and leave the linked folder as it was (review finding).
        target = target.resolve()
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        _remove_orphans(target)
        prefix = f".{target.name}.tmp-{os.getpid()}-"
        staging = Path(tempfile.mkdtemp(prefix=prefix, dir=target.parent))
        # mkdtemp makes the folder private (0700) and the move keeps that mode: give the
        # output the mode any new folder gets (0777 less the umask), as its subfolders have.
        os.chmod(staging, 0o777 & ~_umask())
    except OSError as error:
        raise InputError(located(str(target), None, f"cannot write: {error.strerror}")) from None
    try:
        with _terminate_as_exit() as received:
            yield staging
            if received:
                # The signal's SystemExit was swallowed on the way (raised during class
                # creation, Python wraps it in a RuntimeError, which matplotlib's `except
                # Exception` caught: a review saw a SIGHUP'd run write its report and exit
                # 0, once in ~40): stop here, before the output is put in place.
                raise SystemExit(128 + received[0])
            (staging / MARKER).write_text("written by hevsize\n", encoding="utf-8")
            _swap_into_place(staging, target)
    except OSError as error:
        shutil.rmtree(staging, ignore_errors=True)
        why = error.strerror or str(error)
        raise InputError(located(str(target), None, f"cannot write: {why}")) from None
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise


def _umask() -> int:
    """The process's file-mode creation mask (read by setting it and setting it back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: Signals turned into `SystemExit` while an output folder is being written (SIGHUP does
#: not exist on Windows).
_CLEANUP_SIGNALS = tuple(getattr(signal, n) for n in ("SIGTERM", "SIGHUP") if hasattr(signal, n))


@contextmanager
def _terminate_as_exit() -> Iterator[list[int]]:
    """While active, SIGTERM and SIGHUP raise `SystemExit(128 + signal)`, so that the
    ``except BaseException`` cleanup runs as it does for Ctrl-C (Python's default for
    them is to die at once), and are recorded in the yielded list (for a check once the
    work is done, should the exit have been swallowed). Only the main thread can set
    handlers; elsewhere nothing."""
    received: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield received
        return

    def leave(signum: int, frame: FrameType | None) -> None:
        received.append(signum)
        raise SystemExit(128 + signum)

    previous = {sig: signal.signal(sig, leave) for sig in _CLEANUP_SIGNALS}
    try:
        yield received
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _remove_orphans(target: Path) -> None:
    """Remove the staging folders of `target` that a killed run left behind (their process
    no longer exists; a live run's are left alone). Matched by prefix, not by a glob, so a
    name like ``out[1]`` matches only its own. A retired ``.old-`` folder is never removed:
    left behind, it can hold the only copy of the previous output."""
    prefix = f".{target.name}.tmp-"
    for path in target.parent.iterdir():
        if not path.name.startswith(prefix) or not path.is_dir():
            continue
        pid = path.name[len(prefix) :].split("-", 1)[0]
        if pid.isdigit() and not _alive(int(pid)):
            shutil.rmtree(path, ignore_errors=True)


def _alive(pid: int) -> bool:
    """Whether process `pid` exists (signal 0 probes without sending anything on POSIX;
    on Windows ``os.kill(pid, 0)`` would send CTRL_C_EVENT, so every pid counts as alive
    there and nothing is removed)."""
    if os.name == "nt":
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, ValueError):
        return True  # someone else's process, or no pid at all: leave it alone
    return True


def check_output_dir(
    target: str | Path, *, force: bool = False, inputs: Sequence[str | Path] = ()
) -> None:
    """Raise `InputError` when `target` cannot be (re)placed as an output folder.

    Checked before a long run starts, and again when the run writes. `inputs` are the
    files the run reads: a folder holding one of them is refused, even with `force`, as
    the working folder is (the swap would delete them; a review's ``hevsize design
    inputs/x.yaml -o inputs --force`` replaced the targets file by its report). A path
    the system cannot even look up (a name too long, say) is bad input, not an internal
    error.
    """
    try:
        _check_output_dir(Path(target), force, inputs)
    except OSError as error:
        why = error.strerror or str(error)
        raise InputError(located(str(target), None, f"cannot use as a folder: {why}")) from None


def _check_output_dir(target: Path, force: bool, inputs: Sequence[str | Path]) -> None:
    """`check_output_dir` with the system's own errors left to it."""
    resolved, here = target.resolve(), Path.cwd().resolve()
    if resolved == here or resolved in here.parents:
        problem = "is the working folder or contains it; give the output a folder of its own"
        raise InputError(located(str(target), None, problem))
    for name in inputs:
        source = Path(name).resolve()
        if resolved in source.parents:
            problem = f"holds the input {name}; give the output a folder of its own"
            raise InputError(located(str(target), None, problem))
    # Anything but a folder is refused, not only a regular file: a device, a FIFO, a socket
    # or a symbolic link to one of them would be moved aside and deleted by the swap (an
    # evaluate run with `-o /dev/null`, as root, replaced the null device by its folder).
    if target.is_file():
        raise InputError(located(str(target), None, "exists and is a file, not a folder"))
    if (target.exists() or target.is_symlink()) and not target.is_dir():
        raise InputError(located(str(target), None, "exists and is not a folder"))
    if any(parent.is_file() for parent in target.parents):
        raise InputError(located(str(target), None, "a parent of the folder is a file"))
    if any(parent.exists() and not parent.is_dir() for parent in target.parents):
        raise InputError(located(str(target), None, "a parent of the folder is not a folder"))
    _check_writable(target)
    if target.is_dir() and not force and not (target / MARKER).exists() and any(target.iterdir()):
        raise InputError(
            located(
                str(target),
                None,
                "exists and was not written by hevsize; choose another folder or pass --force",
            )
        )


def _check_writable(target: Path) -> None:
    """Raise `InputError` when no folder can be made where `target` would go: a folder is
    made and removed in its nearest existing parent (``-o /proc/x`` was found only after
    the whole run, when the output was written)."""
    parent = target.parent.absolute()
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    try:
        os.rmdir(tempfile.mkdtemp(prefix=f".{target.name}.check-", dir=parent))
    except OSError as error:
        why = error.strerror or str(error)
        raise InputError(located(str(target), None, f"cannot write: {why}")) from None


def _swap_into_place(staging: Path, target: Path) -> None:
    """Replace `target` by `staging`; the old folder is removed only after the move."""
    if not target.exists():
        os.replace(staging, target)
        return
    prefix = f".{target.name}.old-{os.getpid()}-"
    retired = Path(tempfile.mkdtemp(prefix=prefix, dir=target.parent))
    try:
        os.replace(target, retired / target.name)
    except OSError:
        shutil.rmtree(retired, ignore_errors=True)
        raise
    try:
        os.replace(staging, target)
    except BaseException:  # a failure or a signal between the two moves
        with contextlib.suppress(OSError):
            os.replace(retired / target.name, target)  # the old folder back in place
        if not (retired / target.name).exists():
            shutil.rmtree(retired, ignore_errors=True)  # else it holds the only copy
        raise
    shutil.rmtree(retired, ignore_errors=True)
