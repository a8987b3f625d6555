"""Start-up stays cheap: heavy optional libraries load where they are used, not on import.

``import response`` and ``dfcn-response --help`` are what a user waits for before
anything is computed; ``benchmarks/startup.py`` measures their time against
``import numpy, scipy.linalg``. These tests check the cause: which libraries load.
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys

HEAVY = (
    "matplotlib",
    "xarray",
    "pandas",
    "dask",
    "pyfftw",
    "tqdm",
    "scipy.signal",
    "scipy.optimize",
)


def _loaded(code: str, env: dict | None = None) -> list[str]:
    probe = f"{code}; import sys; print(sorted(m for m in {HEAVY!r} if m in sys.modules))"
    out = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True, env=env
    )
    return ast.literal_eval(out.stdout.strip().splitlines()[-1])


def test_import_response_loads_no_heavy_library() -> None:
    assert _loaded("import response, fixedpoints") == []


def test_help_loads_no_heavy_library() -> None:
    code = (
        "from response.cli.commands import main\n"
        "try:\n    main(['--help'])\nexcept SystemExit as e:\n    assert e.code == 0"
    )
    assert _loaded(f"exec({code!r})") == []


def test_help_survives_an_unusable_matplotlib_backend() -> None:
    env = {**os.environ, "MPLBACKEND": "nonexistent"}
    out = subprocess.run(
        [sys.executable, "-m", "response", "--help"], capture_output=True, text=True, env=env
    )
    assert out.returncode == 0, out.stderr
    assert "usage: dfcn-response" in out.stdout
