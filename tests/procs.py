"""Processes seen through /proc (Linux): the tests that check no worker outlives its run."""

from __future__ import annotations

import signal
import subprocess
from pathlib import Path


def start_cli(cmd: list[str], env: dict[str, str]) -> subprocess.Popen:
    """Start the CLI with piped text output and SIGINT's default action.

    A suite started in the background of a non-interactive shell (``nohup pytest &``)
    inherits SIGINT ignored, and so would the CLI; the tests send it a real SIGINT.
    """
    return subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )


def children(pid: int) -> set[int]:
    """The processes whose parent is ``pid``."""
    kids = set()
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            text = stat.read_text()
        except OSError:
            continue
        if int(text.rsplit(")", 1)[1].split()[1]) == pid:
            kids.add(int(stat.parent.name))
    return kids


def alive(pid: int) -> bool:
    """Whether ``pid`` is a process that has not exited (a zombie counts as exited)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"
