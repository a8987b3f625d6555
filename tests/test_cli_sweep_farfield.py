"""``dfcn-response sweep --far-field``: the sweep's far-field quantity from the command line."""

from __future__ import annotations

import pytest
import xarray as xr

from response.cli import commands as cli
from response.cli import sweep as sweep_cli
from response.cli.commands import build_parser
from response.sweeps.records import FAR_FIELD_Z


@pytest.mark.parametrize(
    ("flags", "quantities"),
    [
        ((), ("modes",)),
        (("--kernel",), ("modes", "kernel")),
        (("--far-field",), ("modes", "far_field")),
        (("--far-field", "--kernel"), ("modes", "kernel", "far_field")),
    ],
)
def test_far_field_flag_asks_for_the_quantity(flags, quantities):
    args = build_parser().parse_args(["sweep", *flags])
    assert sweep_cli._quantities(args) == quantities


def test_sweep_far_field_writes_the_ff_fields(tmp_path, capsys):
    """8-fold j = 1 at p = 10 on the --quick windows (those of tests/test_sweep_farfield.py):
    sweep.nc holds the far field's fields, with the 4 maxima that test counts independently
    (one per separated top mode of positive amplitude), and the table shows them."""
    out = tmp_path / "sw"
    argv = ["sweep", "--N", "2", "--j", "1", "--p", "10", "--quick", "--far-field"]
    argv += ["--workers", "1", "--out", str(out), "--no-progress"]
    assert cli.main(argv) == 0
    printed = capsys.readouterr().out
    with xr.open_dataset(out / "sweep.nc") as ds:
        assert ds.attrs["quantities"] == "modes,far_field" and "n_peaks" not in ds
        case = ds.sel(N=2, j=1, p=10.0)
        assert bool(case.ff_ok) and str(case.ff_reason.values) == ""
        # the slow modes' share on these windows: 0.923804 (tests/test_farfield.py solves it
        # afresh by the Schur route on the default window: 0.923803)
        assert int(case.ff_n_peaks) == 4 and float(case.ff_transmitted) == pytest.approx(
            0.9238, abs=1e-4
        )
        assert abs(float(case.ff_width_exponent) - 0.5) < 2e-4
        assert ds.ff_z.values.tolist() == list(FAR_FIELD_Z)
    head, line = printed.splitlines()[:2]
    assert "ff peaks" in head and "ff width" in head
    fields = line.split()
    assert fields[:2] == ["8f-j1-p10", "ok"] and fields[6:8] == ["4", "0.500"]
