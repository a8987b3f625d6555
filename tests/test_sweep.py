"""Sweeps (response.sweep, dfcn-response sweep): direct calls, flags, netCDF, resume, executors.

Sweeps over ``p`` (normal-form members) and over the stress ratio ``K`` (matched members).

The cases are 8-fold members on the small windows that ``tol = 1e-3`` picks,
compared with one window extended by 2 weak levels (a few seconds each). The
resume tests replace ``slow_modes`` inside the sweep by a counter that hands
back the direct results, so they count recomputed cases at no cost.
"""

from __future__ import annotations

import json
import math
import re
import shutil
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import fixedpoints as fx
import response.sweeps.runner as sweep_mod
from fixedpoints.linear import transport
from fixedpoints.matching import RATIO_RTOL, stress_ratio, stress_ratio_member
from response import analyse_peaks, kernel, slow_modes, sweep
from response.cli.commands import main
from response.report.catalogue import MATCHED_P, FamilySpec
from response.sweeps.store import StoreWarning, case_path

#: The grid of the module's sweep: j = 2 = N is inadmissible (zeta_j = 0), j = 9 > 4N - 1 invalid.
GRID = {"N": 2, "j": [1, 2, 9], "p": [3.0, 10.0]}
#: Small windows: the ones tol = 1e-3 picks, checked against 2 more weak levels.
CHEAP = {"tol": 1e-3, "window": "given", "extend": 2}


def _modes(N: int, j: int, p: float):
    return slow_modes(fx.anisotropic(N, j, p, tol=CHEAP["tol"]), window="given", extend=2)


@pytest.fixture(scope="module")
def direct():
    """slow_modes of the admissible cases, called directly."""
    return {(2, 1, p): _modes(2, 1, p) for p in GRID["p"]}


def _sweep_into_store(tmp_path_factory, grid: dict) -> tuple[xr.Dataset, Path]:
    """The sweep of ``grid`` (two threads) and its store."""
    store = tmp_path_factory.mktemp("sweep-store")
    with ThreadPoolExecutor(2) as ex:
        ds = sweep(**grid, **CHEAP, executor=ex, store=store)
    return ds, store


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """The module's sweep over p and its store."""
    return _sweep_into_store(tmp_path_factory, GRID)


def _values(ds: xr.Dataset) -> xr.Dataset:
    return ds.drop_vars(["seconds"])


def test_values_equal_direct_slow_modes(swept, direct):
    ds, _ = swept
    assert dict(ds.sizes) == {"N": 1, "j": 3, "p": 2, "mode": 6}
    for (N, j, p), S in direct.items():
        case = ds.sel(N=N, j=j, p=p)
        assert str(case.status.values) == "ok"
        assert str(case.kind.values) == S.classification
        assert int(case.n_modes) == len(S) and int(case.n_top) == len(S.top)
        assert bool(case.converged) == S.converged
        assert (int(case.window_m_lo), int(case.window_m_hi)) == S.windows[0]
        for m, mode in enumerate(S.modes):
            for var, value in (
                ("c", mode.c),
                ("D", mode.D),
                ("b", mode.b),
                ("mode_power", mode.power),
            ):
                np.testing.assert_allclose(case[var].values[m], value, rtol=1e-12, atol=0)
            assert str(case.mode_kind.values[m]) == mode.kind
            assert str(case.mode_side.values[m]) == mode.side
            assert bool(case.mode_converged.values[m]) == mode.converged
        stress = S.fixed_point.stress()
        np.testing.assert_allclose(float(case.stress_ratio), stress.xx / stress.zz, rtol=1e-14)
        assert float(case.x0) == 1.0 and float(case.normal_p) == p  # already in normal form
    # Both kinds of response occur on this grid (the p = 3 member is mixed).
    assert {str(ds.kind.sel(N=2, j=1, p=p).values) for p in GRID["p"]} == {"mixed", "hyperbolic"}


def test_inadmissible_and_invalid_cases_are_flagged(swept):
    ds, _ = swept
    for p in GRID["p"]:
        bad = ds.sel(N=2, j=2, p=p)
        assert str(bad.status.values) == "inadmissible"
        assert str(bad.reason.values) == "; ".join(fx.anisotropic(2, 2, p).issues)
        invalid = ds.sel(N=2, j=9, p=p)
        assert str(invalid.status.values) == "invalid"
        assert "j must satisfy 1 <= j <= 4N - 1 = 7" in str(invalid.reason.values)
        for case in (bad, invalid):
            assert np.all(np.isnan(case.c.values)) and np.isnan(float(case.stress_ratio))
            assert int(case.n_modes) == -1 and str(case.kind.values) == ""
    assert ds.attrs["n_cases"] == 6 and ds.attrs["n_ok"] == 2


def test_netcdf_round_trip(swept, tmp_path):
    ds, _ = swept
    path = tmp_path / "sweep.nc"
    ds.to_netcdf(path)
    back = xr.load_dataset(path)
    xr.testing.assert_identical(back, ds)
    assert back.converged.dtype == bool and back.n_modes.dtype == np.int32


def _counting(monkeypatch, direct, fail=None):
    """Replace the sweep's slow_modes by a counter returning the direct results."""
    calls = []

    def fake(fp, **kwargs):
        key = (fp.params["N"], fp.params["j"], fp.params["p"])
        calls.append(key)
        if fail is not None:
            fail(key, len(calls))
        return direct[key]

    monkeypatch.setattr(sweep_mod, "slow_modes", fake)
    return calls


def test_resume_recomputes_only_missing_cases(swept, direct, monkeypatch, tmp_path):
    ds, store = swept
    copy = tmp_path / "store"
    shutil.copytree(store, copy)
    files = sorted(copy.glob("*.json"))
    assert len(files) == 6  # every case, the flagged ones included
    calls = _counting(monkeypatch, direct)
    with ThreadPoolExecutor(1) as ex:
        again = sweep(**GRID, **CHEAP, executor=ex, store=copy)
    assert calls == [] and again.attrs["n_from_store"] == 6
    xr.testing.assert_identical(again, ds.assign_attrs(n_from_store=6))
    # One deleted, one corrupt case file: exactly those two are recomputed.
    (copy / next(f.name for f in files if f.name.startswith("8f-j1-p3."))).unlink()
    (copy / next(f.name for f in files if f.name.startswith("8f-j2-p10."))).write_text("{trunc")
    with ThreadPoolExecutor(1) as ex:
        again = sweep(**GRID, **CHEAP, executor=ex, store=copy)
    assert calls == [(2, 1, 3.0)]  # the inadmissible j = 2 case needs no slow modes
    assert again.attrs["n_from_store"] == 4
    xr.testing.assert_equal(_values(again), _values(ds))
    assert len(list(copy.glob("*.json"))) == 6 and not list(copy.glob("*.tmp"))
    # Other settings: nothing stored applies.
    with ThreadPoolExecutor(1) as ex:
        sweep(**GRID, **CHEAP, rtol=2e-3, executor=ex, store=copy)
    assert sorted(calls[1:]) == sorted(direct)


def _corrupt(path: Path, how: str) -> None:
    """Overwrite the case file ``path`` with JSON that ``SweepRecord`` cannot read back."""
    fields = json.loads(path.read_text())
    content = {
        "empty object": {},
        "array": [],
        "extra key": {**fields, "bogus": 1},
        "missing key": {k: v for k, v in fields.items() if k != "status"},
        "bad mode": {**fields, "modes": [{"c": 1.0, "bogus": 2}]},
        "another case": {**fields, "key": "8f-j1-p10"},
    }[how]
    path.write_text(json.dumps(content))


@pytest.mark.parametrize(
    "how", ["empty object", "array", "extra key", "missing key", "bad mode", "another case"]
)
def test_corrupted_case_file_is_recomputed_with_a_warning(
    swept, direct, monkeypatch, tmp_path, how
):
    """A case file the record cannot be made from (which raised a TypeError from the record
    class) is computed again, with a StoreWarning naming the file, and rewritten."""
    ds, store = swept
    copy = tmp_path / "store"
    shutil.copytree(store, copy)
    path = next(copy.glob("8f-j1-p3.*.json"))
    _corrupt(path, how)
    calls = _counting(monkeypatch, direct)
    with pytest.warns(StoreWarning, match=rf"case file .*{re.escape(path.name)}.* is corrupted"):
        with ThreadPoolExecutor(1) as ex:
            again = sweep(**GRID, **CHEAP, executor=ex, store=copy)
    assert calls == [(2, 1, 3.0)] and again.attrs["n_from_store"] == 5
    xr.testing.assert_equal(_values(again), _values(ds))
    assert json.loads(path.read_text())["key"] == "8f-j1-p3"  # rewritten


class _Killed(BaseException):
    """A sweep killed from outside (not an error of a case)."""


def test_killed_sweep_resumes_where_it_stopped(direct, monkeypatch, tmp_path):
    def kill_second(key, n):
        if n == 2:
            raise _Killed

    calls = _counting(monkeypatch, direct, fail=kill_second)
    with pytest.raises(_Killed), ThreadPoolExecutor(1) as ex:
        sweep(**GRID, **CHEAP, executor=ex, store=tmp_path)
    # One thread runs the cases in order: j = 1 at p = 3 finished, p = 10 was killed (the
    # flagged cases after it may or may not have been stored before the sweep stopped).
    assert calls == [(2, 1, 3.0), (2, 1, 10.0)]
    kept = {f.name.split(".")[0] for f in tmp_path.glob("*.json")}
    assert "8f-j1-p3" in kept and "8f-j1-p10" not in kept
    calls.clear()
    with ThreadPoolExecutor(1) as ex:
        ds = sweep(**GRID, **CHEAP, executor=ex, store=tmp_path)
    assert calls == [(2, 1, 10.0)]  # the killed case and the cheap flagged ones
    assert list(ds.status.values.ravel()).count("ok") == 2


def test_failed_case_is_reported_and_retried(direct, monkeypatch, tmp_path):
    def fail_p10(key, n):
        if key[2] == 10.0:
            raise RuntimeError("no convergence")

    calls = _counting(monkeypatch, direct, fail=fail_p10)
    with ThreadPoolExecutor(1) as ex:
        ds = sweep(2, 1, [3.0, 10.0], **CHEAP, executor=ex, store=tmp_path)
    case = ds.sel(N=2, j=1, p=10.0)
    assert str(case.status.values) == "error"
    assert str(case.reason.values) == "RuntimeError: no convergence"
    assert np.all(np.isnan(case.c.values))
    assert len(list(tmp_path.glob("*.json"))) == 1  # the failed case is not kept
    calls = _counting(monkeypatch, direct)
    with ThreadPoolExecutor(1) as ex:
        ds = sweep(2, 1, [3.0, 10.0], **CHEAP, executor=ex, store=tmp_path)
    assert calls == [(2, 1, 10.0)]
    assert str(ds.status.sel(N=2, j=1, p=10.0).values) == "ok"


def test_store_writes_are_atomic(monkeypatch, tmp_path):
    from response.sweeps import store as sweep_store

    def broken_dump(obj, fh):
        fh.write('{"key": ')
        raise OSError("disk full")

    monkeypatch.setattr(sweep_store.json, "dump", broken_dump)
    with pytest.raises(OSError, match="disk full"), ThreadPoolExecutor(1) as ex:
        sweep(2, 2, 10.0, **CHEAP, executor=ex, store=tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_process_pool_gives_the_same_values(swept, direct, monkeypatch):
    # The counter hands back the direct results in a forked worker; in a spawned one the
    # real slow_modes runs, with the same values.
    ds, _ = swept
    _counting(monkeypatch, direct)
    with ProcessPoolExecutor(1) as ex:
        one = sweep(2, 1, 10.0, **CHEAP, executor=ex)
    xr.testing.assert_equal(_values(one), _values(ds).sel(j=[1], p=[10.0]))


def test_dask_executor_gives_the_same_values(swept, direct, monkeypatch):
    distributed = pytest.importorskip(
        "distributed", reason='the Dask executor needs the dask extra: pip install -e ".[dask]"'
    )
    ds, _ = swept
    calls = _counting(monkeypatch, direct)  # the in-process cluster runs in this process
    with distributed.Client(processes=False, n_workers=1, dashboard_address=None) as client:
        one = sweep(2, 1, 10.0, **CHEAP, executor=client.get_executor())
    assert calls == [(2, 1, 10.0)]
    xr.testing.assert_equal(_values(one), _values(ds).sel(j=[1], p=[10.0]))


def test_kernel_quantities_equal_direct_calls():
    settings = {"depth": 20.0, "n_z": 5}
    with ThreadPoolExecutor(1) as ex:
        ds = sweep(2, 1, 10.0, quantities=("modes", "kernel"), **CHEAP, **settings, executor=ex)
    case = ds.sel(N=2, j=1, p=10.0)
    fp = fx.anisotropic(2, 1, 10.0, tol=CHEAP["tol"])
    K = kernel(fp, 20.0, z=np.geomspace(1, 20, 5), tol=CHEAP["tol"], workers=1)
    A = analyse_peaks(K.x, K.z, K.sigma_zz, symmetric=transport(fp).mirror.symmetric)
    np.testing.assert_allclose(float(case.transmitted), K.transmitted, rtol=1e-12)
    np.testing.assert_allclose(float(case.width_exponent), A.exponents.width_exponent, rtol=1e-12)
    assert int(case.n_peaks) == A.exponents.n_peaks_deepest
    maxima = sorted(pk.position / 20.0 for pk in A.tracks.peaks[-1] if pk.kind == "maximum")
    np.testing.assert_allclose(case.peak_x_over_z.values[: len(maxima)], maxima, atol=1e-15)
    assert bool(case.kernel_converged) == (K.errors.largest() <= CHEAP["tol"])
    # Independent route: the force the slow modes carry (k -> 0 amplitudes) is the kernel's
    # transmitted fraction; measured 4e-5 apart on these windows.
    assert math.isclose(float(case.transmitted), float(case.transmitted_modes), rel_tol=1e-3)


@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        ({"N": 1}, ValueError, "N must be an integer >= 2, got 1"),
        ({"N": 2.0}, TypeError, "N must be an integer"),
        ({"N": [2, 2]}, ValueError, "N must not repeat a value"),
        ({"N": 2, "j": []}, ValueError, "j must hold at least one value"),
        ({"N": 2, "p": 1.0}, ValueError, "p must be > 1, got 1.0"),
        (
            {"N": 2, "quantities": ("kernel",)},
            ValueError,
            r"quantities must be one of .*, got \('kernel',\)",
        ),
        (
            {"N": 2, "window": "all"},
            ValueError,
            r"window must be one of \('converge', 'given'\), got 'all'",
        ),
        ({"N": 2, "depth": 0.5}, ValueError, r"depth must be > 1 \(the kernel .*\), got 0.5"),
        ({"N": 2, "n_z": 2}, ValueError, "n_z must be an integer >= 3, got 2"),
        ({"N": 2, "tol": 2.0}, ValueError, "tol must lie in"),
        ({"N": 2, "executor": 4}, TypeError, "executor must be an Executor, got int 4"),
        ({"N": 2, "symmetric": 1}, TypeError, "symmetric must be True or False, got int 1"),
        ({"N": 2, "p": "10"}, TypeError, "p must be a real number, got str '10'"),
    ],
)
def test_bad_arguments_name_the_parameter(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        sweep(**kwargs)


def test_store_file_is_plain_json(swept):
    _, store = swept
    fields = json.loads(next(store.glob("8f-j1-p10.*.json")).read_text())
    assert fields["status"] == "ok" and len(fields["modes"]) == 6


#: The module sweep's grid and settings as command-line options.
CLI_GRID = ["--N", "2", "--j", "1,2,9", "--p", "3,10", "--tol", "1e-3", "--window", "given"]


def test_cli_writes_dataset_and_figure_from_the_store(swept, tmp_path, capsys):
    ds, store = swept
    copy = tmp_path / "cases"
    shutil.copytree(store, copy)
    argv = ["sweep", *CLI_GRID, "--extend", "2", "--out", str(tmp_path), "--no-progress"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "6 cases (2 ok; 6 read from" in out  # the default store is OUT/cases
    assert "8f-j2-p10       inadmissible  zeta_j = 0" in out
    assert "8f-j1-p3        ok            mixed" in out
    back = xr.load_dataset(tmp_path / "sweep.nc")
    xr.testing.assert_equal(back, ds)
    assert back.attrs["command"] == "dfcn-response " + " ".join(argv)
    assert (tmp_path / "sweep.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (["--N", "1"], "argument --N: each N must be an integer >= 2, got 1 (in '1')"),
        (["--N", "2,x"], "argument --N: each N must be an integer >= 2, got 'x' (in '2,x')"),
        (["--N", ","], "argument --N: must be comma-separated integers >= 2, got ','"),
        (["--j", "1,-1"], "argument --j: each j must be an integer >= 0, got -1 (in '1,-1')"),
        (["--p", "3,3"], "argument --p: must not repeat a value, got '3,3'"),
        (["--p", "1"], "argument --p: each p must be a number > 1, got 1 (in '1')"),
        (["--p", "inf"], "argument --p: each p must be a finite number > 1, got inf (in 'inf')"),
        (["--tol", "2"], "argument --tol: must be a number in (0, 1), got 2"),
        (["--nz", "2"], "argument --nz: must be an integer >= 3, got 2"),
        (["--nz", "3.5"], "argument --nz: must be an integer >= 3, got '3.5'"),
        (["--depth", "1"], "argument --depth: must be a number > 1, got 1"),
        (["--depth", "nan"], "argument --depth: must be a finite number > 1, got nan"),
        (["--extend", "0"], "argument --extend: must be an integer >= 1, got 0"),
        (["--K", "0.8", "--p", "3"], "argument --p: not allowed with argument --K"),
        (["--K", "0"], "argument --K: each K must be a number > 0, got 0 (in '0')"),
        (["--K", "a"], "argument --K: each K must be a number > 0, got 'a' (in 'a')"),
        (["--K", "0.5,0.5"], "argument --K: must not repeat a value, got '0.5,0.5'"),
        (["--window", "all"], "argument --window: invalid choice: 'all'"),
        (["--workers", "2", "--dask", "local"], "not allowed with argument --workers"),
    ],
)
def test_cli_bad_options_exit_2_with_one_line(options, message, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["sweep", *options])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_cli_unwritable_out_exits_2(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(SystemExit) as exit_:
        main(["sweep", "--quick", "--out", str(blocker / "sub")])
    assert exit_.value.code == 2
    assert "cannot write to --out" in capsys.readouterr().err


def test_phase_map_colours_each_case_by_its_kind(swept):
    from matplotlib.figure import Figure

    from response.sweeps.plot import KIND_COLOURS, modes_against_n, phase_map

    ds, _ = swept
    ax = Figure().add_subplot()
    assert phase_map(ds, 1, ax=ax) is ax
    names = list(KIND_COLOURS)
    cells = np.asarray(ax.images[0].get_array())  # rows p = 3, 10; one column N = 2
    assert [names[int(i)] for i in cells[:, 0]] == [str(k) for k in ds.kind.sel(N=2, j=1).values]
    assert ax.get_xlabel() and ax.get_ylabel()
    ax = phase_map(ds, 2)
    assert [t.get_text() for t in ax.texts] == ["inadm.", "inadm."]
    assert modes_against_n(ds, "D").get_ylabel() == r"$D$ of top-controlled modes"
    with pytest.raises(ValueError, match="quantity must be 'c' or 'D', got 'b'"):
        modes_against_n(ds, "b")


def test_cli_interrupted_says_how_to_resume(monkeypatch, tmp_path, capsys):
    import response.cli.sweep as sweep_cli

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep_cli, "sweep", interrupted)
    assert main(["sweep", "--quick", "--out", str(tmp_path), "--workers", "1"]) == 130
    err = capsys.readouterr().err
    assert f"0 finished cases are kept in {tmp_path / 'cases'}: the same command resumes" in err


# ------------------------------------------------------------ the stress-ratio axis K

#: A sweep over K: j = 0 is valid at K = 1 only, j = 1 reaches 0.17 < K < 1 at N = 2 (so 1.5 is
#: out of reach), the j = 2 family is inadmissible near the isotropic point, j = 9 > 4N - 1.
K_GRID = {"N": 2, "j": [0, 1, 2, 9], "K": [0.8, 1.0, 1.5]}


@pytest.fixture(scope="module")
def swept_k(tmp_path_factory):
    """The module's sweep over K and its store."""
    return _sweep_into_store(tmp_path_factory, K_GRID)


def test_family_spec_with_k_builds_the_matched_member():
    spec = FamilySpec(8, j=1, K=0.8)
    assert spec.key == "8f-j1-K0.8" and FamilySpec(8, j=1, p=10.0).key == "8f-j1"
    fp = spec.build(CHEAP["tol"])
    assert abs(stress_ratio(fp) - 0.8) <= RATIO_RTOL
    assert fp.params["p"] == MATCHED_P and fp.params["q0"] == 1.0 and fp.params["x0"] != 1.0
    # Without K nothing changes: the normal form at p.
    np.testing.assert_array_equal(
        FamilySpec(8, j=1, p=10.0).build(1e-3).P, fx.anisotropic(2, 1, 10.0, tol=1e-3).P
    )
    assert FamilySpec(8, K=1.0).key == "8f-iso-K1"
    iso = fx.isotropic(2, 10.0, tol=1e-3)
    np.testing.assert_array_equal(FamilySpec(8, K=1.0).build(1e-3).P, iso.P)
    with pytest.raises(ValueError, match="K must be 1 at the isotropic point .* got 0.8"):
        FamilySpec(8, K=0.8).build(1e-3)
    with pytest.raises(ValueError, match="K must be > 0, got -1"):
        FamilySpec(8, j=1, K=-1.0).build(1e-3)
    with pytest.raises(TypeError, match="K must be a real number, got bool True"):
        FamilySpec(8, j=1, K=True).build(1e-3)
    with pytest.raises(ValueError, match="K selects a 4N-fold member"):
        FamilySpec(6, a=2.0, K=0.8).build(1e-3)


def test_k_sweep_values_equal_direct_slow_modes_of_the_matched_member(swept_k):
    ds, _ = swept_k
    assert dict(ds.sizes) == {"N": 1, "j": 4, "K": 3, "mode": 8}
    assert ds.attrs["parameter"] == "K" and "p" not in ds.dims
    case = ds.sel(N=2, j=1, K=0.8)
    assert str(case.status.values) == "ok"
    fp = stress_ratio_member(2, 1, 0.8, tol=CHEAP["tol"])
    # The K achieved, by the independent route of the member's own stresses.
    assert abs(stress_ratio(fp) - 0.8) <= RATIO_RTOL
    assert abs(float(case.stress_ratio) - 0.8) <= RATIO_RTOL
    assert float(case.x0) == fp.params["x0"] and float(case.p) == MATCHED_P
    # normal_p: the normal-form member q0 = x0 = 1 at that p has nearly the same K (the
    # shift m -> m + nu is exact for integer nu only; measured 3.4e-5 at tol = 1e-3).
    normal = fx.anisotropic(2, 1, float(case.normal_p), tol=CHEAP["tol"])
    assert abs(stress_ratio(normal) - 0.8) < 1e-4
    S = slow_modes(fp, window="given", extend=2)
    assert str(case.kind.values) == S.classification and int(case.n_modes) == len(S)
    for m, mode in enumerate(S.modes):
        for var, value in (("c", mode.c), ("D", mode.D), ("b", mode.b)):
            np.testing.assert_allclose(case[var].values[m], value, rtol=1e-12, atol=0)
        assert str(case.mode_side.values[m]) == mode.side
    # The isotropic point at K = 1: its stress ratio is 1 by the star's symmetry.
    iso = ds.sel(N=2, j=0, K=1.0)
    assert str(iso.status.values) == "ok" and abs(float(iso.stress_ratio) - 1) < 1e-14
    assert float(iso.normal_p) == MATCHED_P and np.isnan(float(iso.x0))


def test_k_sweep_flags_every_case_it_cannot_build(swept_k):
    ds, _ = swept_k
    status = {(int(j), float(K)): str(ds.status.sel(N=2, j=j, K=K).values) for j in
              K_GRID["j"] for K in K_GRID["K"]}  # fmt: skip
    assert status == {
        (0, 0.8): "invalid", (0, 1.0): "ok", (0, 1.5): "invalid",
        (1, 0.8): "ok", (1, 1.0): "invalid", (1, 1.5): "inadmissible",
        (2, 0.8): "inadmissible", (2, 1.0): "invalid", (2, 1.5): "inadmissible",
        (9, 0.8): "invalid", (9, 1.0): "invalid", (9, 1.5): "invalid",
    }  # fmt: skip

    def reason(j, K):
        return str(ds.reason.sel(N=2, j=j, K=K).values)

    assert "K must be 1 at the isotropic point" in reason(0, 0.8)
    assert "ratio = 1 is the isotropic point" in reason(1, 1.0)
    assert "ratio must lie between 0.17" in reason(1, 1.5) and "got 1.5" in reason(1, 1.5)
    assert "not admissible near the isotropic point: zeta_j = 0" in reason(2, 0.8)
    assert "j must be an integer in [1, 7], got 9" in reason(9, 1.0)
    flagged = ds.where(ds.status != "ok")
    assert np.all(np.isnan(flagged.stress_ratio.values[ds.status.values != "ok"]))


def test_k_sweep_netcdf_round_trip_and_resume(swept_k, direct, monkeypatch, tmp_path):
    ds, store = swept_k
    ds.to_netcdf(tmp_path / "k.nc")
    xr.testing.assert_identical(xr.load_dataset(tmp_path / "k.nc"), ds)
    copy = tmp_path / "store"
    shutil.copytree(store, copy)
    calls = _counting(monkeypatch, direct)
    with ThreadPoolExecutor(1) as ex:
        again = sweep(**K_GRID, **CHEAP, executor=ex, store=copy)
    assert calls == [] and again.attrs["n_from_store"] == 12
    xr.testing.assert_identical(again, ds.assign_attrs(n_from_store=12))
    # A p sweep reads nothing of the K sweep's store (the p = 10 member differs from the
    # K-matched one at p = 10), and the identity of a case tells K from p with the same key.
    with ThreadPoolExecutor(1) as ex:
        p_case = sweep(2, 1, 10.0, **CHEAP, executor=ex, store=copy)
    assert calls == [(2, 1, 10.0)] and p_case.attrs["n_from_store"] == 0
    settings = sweep_mod.SweepSettings()
    as_p, as_k = FamilySpec(8, j=1, p=10.0, key="x"), FamilySpec(8, j=1, K=0.8, key="x")
    assert case_path(copy, "x", (as_p, settings)) != case_path(copy, "x", (as_k, settings))


@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        ({"p": 10.0, "K": 0.8}, ValueError, "give p .* or K .*, not both"),
        ({"K": 0.0}, ValueError, "K must be > 0, got 0.0"),
        ({"K": -0.5}, ValueError, "K must be > 0, got -0.5"),
        ({"K": float("nan")}, ValueError, "K must be finite"),
        ({"K": "0.8"}, TypeError, "K must be a real number, got str '0.8'"),
        ({"K": [0.8, 0.8]}, ValueError, "K must not repeat a value"),
        ({"K": []}, ValueError, "K must hold at least one value"),
    ],
)
def test_k_bad_arguments_name_the_parameter(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        sweep(2, 1, **kwargs)


def test_cli_k_sweep_from_the_store(swept_k, tmp_path, capsys):
    ds, store = swept_k
    shutil.copytree(store, tmp_path / "cases")
    grid = ["--N", "2", "--j", "0,1,2,9", "--K", "0.8,1,1.5", "--tol", "1e-3", "--window", "given"]
    argv = ["sweep", *grid, "--extend", "2", "--out", str(tmp_path), "--no-progress"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "12 cases (2 ok; 12 read from" in out
    assert "8f-j1-K0.8      ok            mixed" in out
    assert "8f-j1-K1.5      inadmissible  ValueError: ratio must lie between" in out
    xr.testing.assert_equal(xr.load_dataset(tmp_path / "sweep.nc"), ds)


def test_phase_map_over_k_labels_the_stress_ratio(swept_k):
    from response.sweeps.plot import modes_against_n, phase_map

    ds, _ = swept_k
    ax = phase_map(ds, 1)
    assert ax.get_ylabel() == r"stress ratio $K = \sigma_{xx}/\sigma_{zz}$"
    assert [t.get_text() for t in ax.get_yticklabels()] == ["0.8", "1", "1.5"]
    assert [t.get_text() for t in ax.texts] == ["", "invalid", "inadm."]  # converged: no "?"
    labels = modes_against_n(ds, "c").get_legend_handles_labels()[1]
    assert labels == ["j = 0, K = 1", "j = 1, K = 0.8"]
