"""Test-session set-up.

The suite runs thousands of small dense factorisations; OpenBLAS threads
only add overhead there (measured 10-100x slower on the 2-core CI machine
when other processes compete), so BLAS is pinned to one thread before numpy
is first imported.

Tests marked ``@pytest.mark.slow`` (the rest of a grid whose cheap part runs
every time, see ``tests/test_window_policy.py``) are skipped unless
``--runslow`` is given or ``DFCN_RUNSLOW=1`` is set in the environment.

The suite's dearest items are two runs of a script in a subprocess, each read by
many tests: ``quick_report``, the console script end to end at the reduced size
(``dfcn-response --quick``, every default family, in its default worker
processes; ``tests/test_cli.py``, ``test_cli_parallel.py``,
``test_window_policy.py``), and ``peak_widths_run``, ``examples/peak_widths_vs_depth.py
--quick`` (``tests/test_examples.py``). Each runs once per session. Once
collection shows a test that reads one, it is started in the background and
the tests that read it are moved to the end of the session (in their order),
so that the run overlaps the rest of the suite: the suite is one process, which
leaves most of the second core of the 2-core machine idle. A run still going
when the session ends (``-x``, a failure) is terminated.
"""

import json
import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

ROOT = Path(__file__).resolve().parents[1]


def _console_script() -> list[str]:
    exe = Path(sys.executable).with_name("dfcn-response")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "response"]


#: The background runs by the fixture that reads them: the command (given its output
#: folder) and the longest it may take, in seconds.
BACKGROUND: dict[str, tuple[Callable[[Path], list[str]], float]] = {
    "quick_report": (lambda out: [*_console_script(), "--quick", "--out", str(out)], 900.0),
    "peak_widths_run": (
        lambda out: [
            sys.executable,
            str(ROOT / "examples" / "peak_widths_vs_depth.py"),
            "--quick",
            "--out",
            str(out),
        ],
        600.0,
    ),
}


@dataclass
class _Run:
    """A background run: its folder (``out``, ``stdout``, ``stderr``) and process."""

    folder: Path
    popen: subprocess.Popen
    timeout: float

    @classmethod
    def start(cls, name: str) -> "_Run":
        command, timeout = BACKGROUND[name]
        folder = Path(tempfile.mkdtemp(prefix=f"dfcn-{name}-"))
        (folder / "out").mkdir()
        with open(folder / "stdout", "w") as out, open(folder / "stderr", "w") as err:
            popen = subprocess.Popen(
                command(folder / "out"),
                stdout=out,
                stderr=err,
                text=True,
                env={**os.environ, "OPENBLAS_NUM_THREADS": "1", "MPLBACKEND": "Agg"},
            )
        return cls(folder, popen, timeout)

    def result(self) -> tuple[Path, subprocess.CompletedProcess]:
        """The output folder and the finished process (waited for)."""
        try:
            rc = self.popen.wait(self.timeout)
        except subprocess.TimeoutExpired:
            self.popen.kill()
            rc = self.popen.wait()
        text = {f: (self.folder / f).read_text() for f in ("stdout", "stderr")}
        proc = subprocess.CompletedProcess(self.popen.args, rc, text["stdout"], text["stderr"])
        return self.folder / "out", proc


_RUNS: dict[str, _Run] = {}


def _result(name: str) -> tuple[Path, subprocess.CompletedProcess]:
    if name not in _RUNS:  # not foreseen at collection: run it now
        _RUNS[name] = _Run.start(name)
    return _RUNS[name].result()


def pytest_addoption(parser):
    parser.addoption(
        "--runslow", action="store_true", default=False, help="also run tests marked slow"
    )


def pytest_collection_modifyitems(config, items):
    if config.getoption("--runslow") or os.environ.get("DFCN_RUNSLOW") == "1":
        return
    skip = pytest.mark.skip(reason="slow: pass --runslow or set DFCN_RUNSLOW=1")
    for item in items:
        if item.get_closest_marker("slow") is not None:
            item.add_marker(skip)


@pytest.hookimpl(trylast=True)
def pytest_collection_finish(session):
    """Start the background runs the selected tests read and move those tests last."""
    if session.config.option.collectonly:
        return
    items = session.items
    readers = {name: [] for name in BACKGROUND}
    for item in items:
        if item.get_closest_marker("skip") is not None:
            continue
        for name in BACKGROUND:
            if name in getattr(item, "fixturenames", ()):
                readers[name].append(item)
    late = {id(item) for group in readers.values() for item in group}
    for name, group in readers.items():
        if group and name not in _RUNS:
            _RUNS[name] = _Run.start(name)
    items[:] = [i for i in items if id(i) not in late] + [i for i in items if id(i) in late]


def pytest_sessionfinish(session):
    for run in _RUNS.values():
        if run.popen.poll() is None:
            run.popen.terminate()
            try:
                run.popen.wait(30)
            except subprocess.TimeoutExpired:
                run.popen.kill()
                run.popen.wait()
        shutil.rmtree(run.folder, ignore_errors=True)
    _RUNS.clear()


@pytest.fixture(scope="session")
def quick_report():
    """``(out, proc, summary)`` of ``dfcn-response --quick --out out``: the console script
    end to end at the reduced size, every default family (``summary`` None if it failed)."""
    out, proc = _result("quick_report")
    summary = json.loads((out / "summary.json").read_text()) if proc.returncode == 0 else None
    return out, proc, summary


@pytest.fixture(scope="session")
def peak_widths_run():
    """``(out, proc)`` of ``examples/peak_widths_vs_depth.py --quick --out out``."""
    return _result("peak_widths_run")
