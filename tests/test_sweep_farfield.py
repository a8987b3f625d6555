"""The sweep's far-field quantity (``quantities=("modes", "far_field")``).

Two 8-fold members on the small windows that ``tol = 1e-3`` picks (as in
tests/test_sweep.py): ``j = 1`` at ``p = 10``, hyperbolic (six top-controlled
modes, four with a positive load amplitude), and the isotropic state at
``p = 10``, elliptic. Their slow modes are computed once; the sweeps replace
``slow_modes`` inside the runner by a counter handing them back, so each
sweep costs its far fields only. The isotropic member has no far field (its
top slow modes' share of the force vanishes with ``k``): it records why, and
the Poisson profiles of its modes are checked apart. The far-field fields are checked against
routes that do not use the peak finder: the peak count against the modes'
positive amplitudes and separations, the peak directions against their ``c``,
the width exponent against the closed forms (``s^2 = 2 D z + w0^2`` of a
drifting Gaussian, the exactly self-similar Poisson profile).
"""

from __future__ import annotations

import json
import math
import shutil
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import fixedpoints as fx
import response.cli.sweep as sweep_cli
import response.sweeps.runner as sweep_mod
from response import analyse_peaks, far_field, slow_modes, sweep
from response.cli import commands as cli
from response.cli.commands import build_parser
from response.kernels import farfield
from response.kernels.farfield import SHARE_STEP
from response.kernels.farshare import slow_share
from response.sweeps.records import FAR_FIELD_PEAK_Z, FAR_FIELD_Z, SweepRecord, SweepSettings
from response.sweeps.runner import sweep_cases
from response.sweeps.store import case_path

CHEAP = {"tol": 1e-3, "window": "given", "extend": 2}
FF = ("modes", "far_field")


@pytest.fixture(scope="module")
def direct():
    """slow_modes of the two members, called directly (keyed as the sweep's fake needs)."""
    return {
        (2, 1, 10.0): slow_modes(fx.anisotropic(2, 1, 10.0, tol=1e-3), window="given", extend=2),
        (2, 0, 10.0): slow_modes(fx.isotropic(2, 10.0, tol=1e-3), window="given", extend=2),
    }


def _counting(monkeypatch, direct):
    """Replace the sweep's slow_modes by a counter returning the direct results."""
    calls = []

    def fake(fp, **kwargs):
        key = (fp.params["N"], fp.params.get("j", 0), fp.params["p"])
        calls.append(key)
        return direct[key]

    monkeypatch.setattr(sweep_mod, "slow_modes", fake)
    return calls


@pytest.fixture(scope="module")
def swept(direct, tmp_path_factory):
    """The far-field sweep of both members (j = 0, 1 at p = 10) and its store."""
    mp = pytest.MonkeyPatch()
    calls = _counting(mp, direct)
    store = tmp_path_factory.mktemp("ff-store")
    try:
        with ThreadPoolExecutor(1) as ex:
            ds = sweep(2, [0, 1], 10.0, quantities=FF, **CHEAP, executor=ex, store=store)
    finally:
        mp.undo()
    assert sorted(calls) == sorted(direct)  # one slow-mode call per case
    return ds, store


def _separated_positive_modes(S, z: float, w0: float = 1.0) -> list:
    """Top hyperbolic modes with a positive load amplitude, after checking each adjacent
    pair is farther apart than the sum of their widths ``s = sqrt(2 D z + w0^2)`` (two equal
    Gaussians have two maxima exactly when ``d > 2 s``)."""
    pos = sorted((m for m in S.top if m.sigma_zz.real > 0), key=lambda m: m.c)
    assert all(m.kind == "hyperbolic" for m in pos)
    s = [math.sqrt(2 * m.D * z + w0**2) for m in pos]
    for a, b, sa, sb in zip(pos, pos[1:], s, s[1:], strict=False):
        assert (b.c - a.c) * z > sa + sb
    return pos


def test_hyperbolic_member_far_field_fields(swept, direct):
    ds, _ = swept
    S = direct[(2, 1, 10.0)]
    case = ds.sel(N=2, j=1, p=10.0)
    assert str(case.status.values) == "ok" and str(case.kind.values) == "hyperbolic"
    assert bool(case.ff_ok) and str(case.ff_reason.values) == ""
    # Independent count: 4 separated maxima, one per positive-amplitude mode (the two with
    # A = -0.064 at c = +-0.91 are troughs), of the 6 top-controlled modes.
    pos = _separated_positive_modes(S, FAR_FIELD_PEAK_Z)
    assert len(S.top) == 6 and len(pos) == 4
    assert int(case.ff_n_peaks) == len(pos)
    # Directions: each maximum sits at its mode's c, within a quarter of the width s / z
    # (measured: 1e-9 for the central pair, 0.0016 = 0.1 s / z for the outer pair, pushed by
    # the trough next to it).
    x = case.ff_peak_x_over_z.values[: len(pos)]
    for m, xz in zip(pos, x, strict=True):
        assert abs(xz - m.c) < 0.25 * math.sqrt(2 * m.D * FAR_FIELD_PEAK_Z + 1) / FAR_FIELD_PEAK_Z
    # Width law: d ln s / d ln z = 1/2 * 2Dz / (2Dz + w0^2) lies within 1 / (4 D z_min) of 1/2
    # (2e-4 here; measured 1.6e-5 on this window's modes with the 1e-4 cutoff).
    D_min = min(m.D for m in pos)
    assert abs(float(case.ff_width_exponent) - 0.5) < 1 / (4 * D_min * FAR_FIELD_Z[0])
    assert bool(case.ff_peaks_converged)
    # The profiles are far_field's on the case's own modes.
    F = far_field(S.fixed_point, np.asarray(FAR_FIELD_Z), modes=S)
    assert float(case.ff_transmitted) == pytest.approx(F.transmitted, rel=1e-12)
    assert float(case.ff_transmitted) == pytest.approx(S.transmitted.real / S.injected_force)
    by_depth = case.ff_n_peaks_by_depth.values
    assert by_depth.shape == (len(FAR_FIELD_Z),) and by_depth[FAR_FIELD_Z.index(1e4)] == 4
    assert case.warnings.values == ""  # a hyperbolic top-controlled member: a half space


def test_elliptic_member_far_field_is_refused_where_its_share_vanishes(swept, direct):
    """8-fold isotropic p = 10: the top slow modes' share of the injected force falls as k
    (solved afresh by an ordered Schur basis at the modes' k_1 and k_1 / sqrt 10: the ratio
    is 1 / sqrt 10 to 1e-3), so the half space carries no force to the far field and the case
    records the refusal (it recorded ff_ok True, transmitted 3.2e-4, before the check)."""
    ds, _ = swept
    S = direct[(2, 0, 10.0)]
    case = ds.sel(N=2, j=0, p=10.0)
    assert str(case.status.values) == "ok" and str(case.kind.values) == "elliptic"
    assert all(m.kind == "elliptic" for m in S.top)
    reason = str(case.ff_reason.values)
    assert not bool(case.ff_ok) and reason.startswith("NoTransmissionError: ")
    assert "not conserved as k -> 0" in reason
    assert int(case.ff_n_peaks) == -1 and np.isnan(float(case.ff_width_exponent))
    k1 = min(m.sigma_k for m in S.top)
    a, b = slow_share(S, k1), slow_share(S, k1 / SHARE_STEP)
    assert b.alpha / a.alpha == pytest.approx(1 / SHARE_STEP, rel=1e-3)


def test_poisson_far_field_profiles_are_self_similar(direct):
    """The width law and the peak count of the sweep's elliptic far fields (moved from the
    8-fold isotropic case, refused now), on the profiles of its modes, the two Poisson
    profiles A (b z / pi) / ((x - c z)^2 + b^2 z^2) of each sub-network: self-similar, so the
    half width is exactly ~ z (exponent 1; measured 1 - 9e-7 from the half widths on the x
    grid), and one maximum, since b z (0.92 z, 1.08 z) is wider than the spread of c z (0.075
    z, 0.088 z), the mirror-symmetric sum peaking at x = 0 (within the grid step b z_min / 8)."""
    S = direct[(2, 0, 10.0)]
    assert max(abs(m.c) for m in S.top) < min(m.b for m in S.top)
    terms = [farfield._Term("poisson", m.c, m.b, m.sigma_zz.real) for m in S.top]
    z = np.asarray(FAR_FIELD_Z)
    dx = min(m.b for m in S.top) * z[0] / 8
    n = 2 * math.ceil(100 * max(m.b for m in S.top) * z[-1] / dx)
    x = (np.arange(n) - n // 2) * dx
    fields = np.zeros((3, z.size, x.size))
    farfield._add_profile(fields, terms[0], x[None, :], z[:, None], 1.0)
    for t in terms[1:]:
        farfield._add_profile(fields, t, x[None, :], z[:, None], 1.0)
    A = analyse_peaks(x, z, fields[0], symmetric=True, elliptic=True)
    assert abs(float(A.exponents.width_exponent) - 1.0) < 1e-5
    at = FAR_FIELD_Z.index(FAR_FIELD_PEAK_Z)
    maxima = [pk.position for pk in A.tracks.peaks[at] if pk.kind == "maximum"]
    assert len(maxima) == 1 and abs(maxima[0]) <= dx


def test_far_field_that_does_not_exist_is_a_record_with_the_reason(direct, monkeypatch):
    """far_field raising (ill-posed top-controlled modes) leaves status ok, ff_ok False."""
    _counting(monkeypatch, direct)
    why = "8-fold j=1: the top-controlled mode(s) c = 0.3 are ill-posed (D or b < 0)"

    def refuse(*args, **kwargs):
        raise ValueError(why)

    monkeypatch.setattr(sweep_mod, "far_field", refuse)
    with ThreadPoolExecutor(1) as ex:
        ds = sweep(2, 1, 10.0, quantities=FF, **CHEAP, executor=ex)
    case = ds.sel(N=2, j=1, p=10.0)
    assert str(case.status.values) == "ok" and not bool(case.ff_ok)
    assert str(case.ff_reason.values) == f"ValueError: {why}"
    assert int(case.ff_n_peaks) == -1 and np.isnan(float(case.ff_width_exponent))
    assert str(case.kind.values) == "hyperbolic"  # the modes are kept


def test_dataset_variables_and_netcdf_round_trip(swept, tmp_path):
    ds, _ = swept
    for name in ("ff_ok", "ff_n_peaks", "ff_width_exponent", "ff_transmitted", "ff_reason"):
        assert ds[name].dims == ("N", "j", "p") and ds[name].attrs["long_name"]
    assert ds.ff_peak_x_over_z.dims == ("N", "j", "p", "ff_peak")
    assert ds.ff_n_peaks_by_depth.dims == ("N", "j", "p", "ff_z")
    assert ds.ff_z.values.tolist() == list(FAR_FIELD_Z)
    assert ds.attrs["quantities"] == "modes,far_field" and "far fields" in ds.attrs["title"]
    assert "n_peaks" not in ds  # no kernel computed
    path = tmp_path / "ff.nc"
    ds.to_netcdf(path)
    xr.testing.assert_identical(xr.load_dataset(path), ds)


def test_resumed_store_recomputes_nothing(swept, direct, monkeypatch, tmp_path):
    ds, store = swept
    copy = tmp_path / "store"
    shutil.copytree(store, copy)
    calls = _counting(monkeypatch, direct)
    with ThreadPoolExecutor(1) as ex:
        again = sweep(2, [0, 1], 10.0, quantities=FF, **CHEAP, executor=ex, store=copy)
    assert calls == [] and again.attrs["n_from_store"] == 2
    xr.testing.assert_identical(again, ds.assign_attrs(n_from_store=2))
    fields = json.loads(next(copy.glob("8f-j1-p10.*.json")).read_text())
    assert fields["ff_n_peaks"] == 4 and len(fields["ff_n_peaks_by_depth"]) == len(FAR_FIELD_Z)
    # A modes-only sweep does not read the far-field files (another digest), and back.
    with ThreadPoolExecutor(1) as ex:
        sweep(2, 1, 10.0, **CHEAP, executor=ex, store=copy)
    assert calls == [(2, 1, 10.0)]


def test_digests_of_existing_quantity_sets_are_unchanged():
    """The far field's settings are left out of the store identity of the other quantity sets:
    the digests are those of the store before the far field existed (commit e739323)."""
    spec, spec_k = sweep_cases([2], [1], [10.0])[0], sweep_cases([2], [1], K=[0.5])[0]
    before = {
        SweepSettings(): ("799c910f2072f897", "4b3a2d04d4e40ac6"),
        SweepSettings(quantities=("modes", "kernel")): ("c233f839fe858ebd", "1100ab305ec08ba0"),
        SweepSettings(cutoff=1e-4): ("c5e18bccb7c8dde9", "7c1f2d659dc5e281"),
        SweepSettings(quantities=("modes", "kernel"), depth=1000.0, cutoff=1e-4): (
            "492a9b4f3573696a",
            "9056d0774d0b7654",
        ),
    }
    root = Path(".")
    for settings, digests in before.items():
        names = [case_path(root, s.key, (s, settings)).name for s in (spec, spec_k)]
        assert tuple(name.split(".")[-2] for name in names) == digests  # key.digest.json
    ff = SweepSettings(quantities=FF, far_field_z=FAR_FIELD_Z)
    plain = case_path(root, spec.key, (spec, SweepSettings()))
    assert case_path(root, spec.key, (spec, ff)) != plain


def test_records_stored_before_the_far_field_load():
    """A store file without the ff_ fields (written before they existed) is read back."""
    fields = SweepRecord(key="8f-j1-p10", N=2, j=1, p=10.0, status="ok").to_dict()
    old = {k: v for k, v in fields.items() if not k.startswith("ff_")}
    rec = SweepRecord.from_dict(old)
    assert not rec.ff_ok and rec.ff_n_peaks == -1 and rec.ff_n_peaks_by_depth == ()


@pytest.mark.parametrize(
    ("quantities", "match"),
    [
        (("far_field",), r"quantities must be one of .*'far_field'.*, got \('far_field',\)"),
        (("modes", "far_field", "bogus"), r"quantities must be one of .*, got .*'bogus'"),
        (("kernel", "far_field"), r"quantities must be one of"),
    ],
)
def test_bad_quantities_name_the_parameter(quantities, match):
    with pytest.raises(ValueError, match=match):
        sweep(2, 1, 10.0, quantities=quantities)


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


def test_cli_sweep_far_field_writes_the_ff_fields(swept, tmp_path, capsys):
    """``dfcn-response sweep --far-field`` on the 8-fold j = 1 case of this module's sweep
    (--quick's windows, with the depth and depths of the API's defaults, so that its case
    is read from a copy of that sweep's store: the command line's plumbing at no solve):
    sweep.nc holds the far field's fields, equal to the API's, and the table shows them."""
    ds, store = swept
    copy = tmp_path / "store"
    shutil.copytree(store, copy)
    out = tmp_path / "sw"
    argv = ["sweep", "--N", "2", "--j", "1", "--p", "10", "--quick", "--depth", "100", "--nz"]
    argv += ["12", "--far-field", "--workers", "1", "--store", str(copy), "--out", str(out)]
    assert cli.main([*argv, "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "1 cases (1 ok; 1 read from" in printed
    api = ds.sel(N=2, j=1, p=10.0)
    with xr.open_dataset(out / "sweep.nc") as nc:
        assert nc.attrs["quantities"] == "modes,far_field" and "n_peaks" not in nc
        case = nc.sel(N=2, j=1, p=10.0)
        assert bool(case.ff_ok) and int(case.ff_n_peaks) == 4  # the count tested above
        for name in ("ff_transmitted", "ff_width_exponent", "ff_peak_x_over_z"):
            np.testing.assert_array_equal(case[name].values, api[name].values)
        assert nc.ff_z.values.tolist() == list(FAR_FIELD_Z)
    head, line = printed.splitlines()[:2]
    assert "ff peaks" in head and "ff width" in head
    fields = line.split()
    assert fields[:2] == ["8f-j1-p10", "ok"] and fields[6:8] == ["4", "0.500"]
