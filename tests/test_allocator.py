"""`hevsize.allocator`: applied once on glibc, left alone when the user says so."""

from __future__ import annotations

import os
import platform
import subprocess
import sys

import pytest

CODE = "from hevsize.allocator import keep_freed_memory as k; print(k(), k())"


def _run(**env: str) -> str:
    clean = {n: v for n, v in os.environ.items() if not n.startswith(("MALLOC_", "HEVSIZE_"))}
    result = subprocess.run(
        [sys.executable, "-c", CODE], env={**clean, **env}, capture_output=True, text=True
    )
    assert result.returncode == 0, result.stderr
    return result.stdout.strip()


@pytest.mark.skipif(
    platform.system() != "Linux" or platform.libc_ver()[0] != "glibc", reason="glibc only"
)
def test_applied_on_glibc() -> None:
    assert _run() == "True True"


def test_user_settings_win() -> None:
    """Any MALLOC_* variable, or HEVSIZE_KEEP_FREED_MEMORY=0, leaves malloc alone."""
    assert _run(MALLOC_ARENA_MAX="2") == "False False"
    assert _run(HEVSIZE_KEEP_FREED_MEMORY="0") == "False False"
