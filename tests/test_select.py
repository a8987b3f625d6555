"""``dfcn-response select`` (response.cli.select): presets, the paper's stress claim, a run."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

import fixedpoints as fx
from fixedpoints.nonlinear import injected_stress, nonlinear_slab, preset
from response.bvp.boxlinear import box_spectrum
from response.cli.commands import main
from response.cli.select import parse_plate
from response.kernels.realslab import richardson, slab_load
from response.kernels.selected import KINDS, selected_response


def test_presets_and_the_papers_equal_stress_claim():
    """BC2 as printed injects xi times the vertical force of BC1; BC2-equal the same."""
    star = fx.fourfold_star(2)
    xi = star.xi
    bc1 = injected_stress(star, preset("BC1"))
    # by hand: two chains at theta = +-pi/8 of strength f_5 = xi^5, density 1
    assert bc1 == pytest.approx(2 * xi**5 * math.cos(math.pi / 8) ** 2, rel=1e-14)
    assert injected_stress(star, preset("BC2")) / bc1 == pytest.approx(xi, rel=1e-14)
    assert injected_stress(star, preset("BC2-equal")) / bc1 == pytest.approx(1.0, rel=1e-14)
    with pytest.raises(ValueError, match="preset must be one of"):
        preset("BC3")


def test_parse_plate():
    assert parse_plate("0,5=1 1,5=2.5", sixfold=False) == {(0, 5): 1.0, (1, 5): 2.5}
    assert parse_plate("0=2;1=3", sixfold=True) == {0: 2.0, 1: 3.0}
    with pytest.raises(ValueError, match="n,m=value"):
        parse_plate("0=2", sixfold=False)


def test_select_run_writes_figures_and_the_selected_point(tmp_path, capsys):
    out = tmp_path / "sel"
    argv = ["select", "--a", "2", "--bottom", "absorbing", "--depth", "8,12", "--out", str(out)]
    rc = main([*argv, "--kernel-depth", "20", "--kernel", "homogeneous"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "d=12: unique; bulk sixfold a=2" in text
    # the selected state's kernel: 6-fold a = 2 transmits 1 - a^-2 = 0.75
    assert "response of the selected state: <Kernel 6-fold a=2" in text
    assert "transmitted 0.75," in text
    summary = json.loads((out / "select.json").read_text())
    rows = summary["results"]
    assert [r["depth"] for r in rows] == [8.0, 12.0]
    for row in rows:
        # selected a = the top density; its closed-form stress (3/4)(2a + 2/a)
        assert row["a"] == pytest.approx(2.0, abs=1e-4)
        assert row["sigma_zz"] == pytest.approx(0.75 * (2 * 2 + 2 / 2), rel=1e-4)
        assert row["drift_zz"] < 1e-10
    for name in ("densities_vs_z.png", "distance_vs_z.png", "selected_vs_depth.png"):
        assert (out / name).stat().st_size > 1000
    assert "the homogeneous kernel of the nearest fixed point" in text
    assert summary["kernel"]["kind"] == "homogeneous"
    assert summary["kernel"]["transmitted"] == pytest.approx(0.75, abs=5e-4)


def test_select_kernel_is_the_real_slabs_by_default(tmp_path, capsys):
    """--kernel-depth without --kernel: the response about the deepest slab's own state,
    the same kernel as response.kernel(slab, z) on the same slab (6-fold a = 2 over an
    absorbing bottom at d = 3: 0.7742 against the homogeneous 0.75)."""
    out = tmp_path / "sel"
    argv = ["select", "--a", "2", "--bottom", "absorbing", "--depth", "3", "--out", str(out)]
    quick = ["--no-check", "--no-relax", "--no-progress"]
    assert main([*argv, "--kernel-depth", "3", *quick]) == 0
    text = capsys.readouterr().out
    assert "the real-slab kernel, about the z-dependent state of" in text
    record = json.loads((out / "select.json").read_text())["kernel"]
    assert record["kind"] == "real" and record["depth"] == 3.0 and record["refine"] >= 1
    # transmitted = sigma_hat_zz(k = 0, d) / injected force, from the linearised slab at k = 0
    slab = nonlinear_slab(fx.sixfold_star(), 3.0, {0: 2.0, 1: 2.0}, check=False, relax_check=False)
    problem = slab_load(slab, "needle")
    mesh_z, mesh_P = problem.mesh(record["refine"])
    k0 = [
        box_spectrum(
            problem.boxes(mesh_z[::step], mesh_P[::step]),
            np.array([0.0]),
            problem.load.footprint,
            np.array([3.0]),
        )[0]
        for step in (1, 2)
    ]
    k0 = richardson(*k0) if record["extrapolated"] else k0[0]  # the kernel's mesh rule
    transmitted = k0[0, 0, 0].real / problem.load.injected_force[1]
    assert record["transmitted"] == pytest.approx(transmitted, rel=1e-9)
    assert f"transmitted {record['transmitted']:.6g}" in text


def test_selected_response_refuses_what_it_cannot_compute():
    slab = nonlinear_slab(fx.sixfold_star(), 3.0, {0: 2.0, 1: 2.0})
    with pytest.raises(ValueError, match=r"depth must lie in \(0, 3\] for the real-slab"):
        selected_response(slab, 4.0)
    with pytest.raises(ValueError, match="kind must be one of"):
        selected_response(slab, kind="bulk")
    with pytest.raises(TypeError, match="slab must be a NonlinearSlab"):
        selected_response(fx.sixfold(2.0))
    broken = dataclasses.replace(slab, status="not converged")
    for kind in KINDS:
        with pytest.raises(ValueError, match="has not converged"):
            selected_response(broken, kind=kind)
    with pytest.raises(ValueError, match="not ingoing at the top plate"):
        selected_response(slab, kind="homogeneous", load={3: 1.0})
    with pytest.raises(ValueError, match="must be finite"):
        selected_response(slab, kind="homogeneous", load={0: float("nan")})


def test_select_refuses_a_real_kernel_below_the_deepest_slab(tmp_path, capsys):
    argv = ["select", "--a", "2", "--depth", "3,5", "--out", str(tmp_path / "s")]
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--kernel-depth", "6"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "--kernel-depth" in err and "at most 5 lambda" in err
    assert not (tmp_path / "s").exists()


def test_select_needs_one_condition(capsys):
    with pytest.raises(SystemExit):
        main(["select", "--a", "2", "--preset", "BC1"])
    assert "exactly one of" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("option", "value", "words"),
    [
        ("--depth", "8,-1", "each depth must be a number in (0, 10000] lambda, got -1"),
        ("--depth", "8,x", "each depth must be a number"),
        ("--depth", "8,8", "must not repeat a value"),
        ("--levels", "-10", "must be two integers m_lo < m_hi"),
        ("--levels", "3,-10", "must be two integers m_lo < m_hi"),
        ("--levels", "-10,2.5", "each level must be an integer in [-1000, 1000], got '2.5'"),
        ("--window-tol", "0", "must be a number in (0, 1), got 0"),
        ("--window-tol", "nan", "must be a finite number"),
        ("--h-max", "-0.5", "must be a number > 0"),
        ("--N", "9", "must be an integer in [2, 8], got 9"),
        ("--a", "0", "must be a number > 0, got 0"),
        ("--kernel-depth", "inf", "must be a finite number"),
    ],
)
def test_select_refuses_bad_numbers_at_the_door(option, value, words, capsys, tmp_path):
    given = f"{option}={value}"  # "--levels=-10" as the README writes it
    argv = ["select", "--a", "2", "--out", str(tmp_path / "s"), given]
    if option == "--a":
        argv = ["select", "--out", str(tmp_path / "s"), given]
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert words in err and option in err
    assert not (tmp_path / "s").exists()


@pytest.mark.parametrize(
    ("option", "value", "words"),
    [
        ("--top", "0,5", "plate entries are n,m=value"),
        ("--top", "0,x=1", "invalid literal"),
        ("--bottom", "0=1", "give n,m=value"),
    ],
)
def test_select_refuses_bad_plates_at_the_door(option, value, words, capsys, tmp_path):
    argv = ["select", "--out", str(tmp_path / "s"), f"{option}={value}"]
    if option == "--bottom":
        argv += ["--preset", "BC1"]
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and f"argument {option}" in err and words in err
    assert not (tmp_path / "s").exists()


# (options after "select", the option the message names, words it holds): each refused with
# one line and exit status 2 before anything is computed (several were a traceback and exit
# status 1 from inside the slab solver, "--depth 5,,10" silently ran two depths).
DOOR_CASES = [
    (["--top", "garbage"], "--top", "plate entries are n,m=value (6-fold n=value), got 'garbage'"),
    (["--top", "0,5=x"], "--top", "plate entry '0,5=x': the value must be a number, got 'x'"),
    (["--top", "a,5=1"], "--top", "plate entry 'a,5=1': n and m must be integers"),
    (["--top", "0,5=1 0,5=2"], "--top", "plate entry '0,5=2': 0,5 is given twice"),
    (["--top", "3,5=1"], "--top", "direction n = 3 (theta = 112.5 deg) is not ingoing at the top"),
    (
        ["--top", "0,5=-1"],
        "--top",
        "top[(0, 5)] must lie in [0, 1e+06] (a density, at most MAX_DENSITY), got -1.0",
    ),
    (["--top", "0,5=nan"], "--top", "top[(0, 5)] must be finite, got nan"),
    (["--top", "0,5=0 1,5=0"], "--top", "must prescribe at least one positive ingoing density"),
    (["--top", "0,5=1", "--levels=-3,3"], "--top", "level m = 5 lies outside the window -3 .. 3"),
    (["--preset", "BC1", "--levels=-3,3"], "--levels", "top: level m = 5 lies outside"),
    (["--preset", "BC1", "--levels=0,2"], "--levels", "spanning at least four levels"),
    (["--a", "2", "--levels=-3,3"], "--levels", "the 6-fold model has the single level m = 0"),
    (
        ["--preset", "BC1", "--bottom", "sticky"],
        "--bottom",
        "must be mirror, reflecting, absorbing",
    ),
    (["--preset", "BC1", "--bottom", "0,5=1"], "--bottom", "is not ingoing at the bottom plate"),
    (
        ["--a", "2", "--bottom", "3=-1"],
        "--bottom",
        "bottom[3] must lie in [0, 1e+06] (a density, at most MAX_DENSITY), got -1.0",
    ),
    (["--a", "2", "--depth", "5,,10"], "--depth", "lambda, got '5,,10' (an empty entry)"),
    (["--a", "2", "--depth", "5,"], "--depth", "lambda, got '5,' (an empty entry)"),
]


@pytest.mark.parametrize(("given", "option", "words"), DOOR_CASES)
def test_select_refuses_bad_input_before_computing(
    given, option, words, capsys, tmp_path, monkeypatch
):
    import response.cli.select as select_cli

    def computed(*args, **kwargs):
        raise AssertionError("a slab was solved although the options were refused")

    monkeypatch.setattr(select_cli, "nonlinear_slab", computed)
    with pytest.raises(SystemExit) as exc:
        main(["select", "--out", str(tmp_path / "s"), *given])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert f"argument {option}:" in err and words in err, err
    assert not (tmp_path / "s").exists()


def test_select_json_is_replaced_atomically(tmp_path, monkeypatch, capsys):
    # A rerun into the same folder needs --overwrite now (it was replaced silently, and with
    # it a user's files): refused, the previous select.json stays whole; with --overwrite and
    # a disk that refuses the new file, one line, exit status 1 and no temporary file.
    from response.util import atomic

    out = tmp_path / "sel"
    argv = ["select", "--a", "2", "--bottom", "absorbing", "--depth", "8", "--out", str(out)]
    assert main([*argv, "--no-check", "--no-relax"]) == 0
    first = (out / "select.json").read_text()
    assert json.loads(first)["results"][0]["depth"] == 8.0
    capsys.readouterr()
    with pytest.raises(SystemExit) as info:
        main([*argv, "--no-check"])
    assert info.value.code == 2 and "--overwrite" in capsys.readouterr().err
    assert (out / "select.json").read_text() == first  # the previous file, whole

    def full_disk(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic.os, "replace", full_disk)
    assert main([*argv, "--no-check", "--overwrite"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "No space left" in err[0] and "select.json" in err[0]
    assert not list(out.glob("*.tmp"))
    assert list(out.iterdir()) == []  # the earlier output removed, the new one never in place


def test_select_shows_its_progress_on_stderr(tmp_path, capsys):
    argv = ["select", "--a", "2", "--bottom", "absorbing", "--depth", "6,8", "--no-check"]
    assert main([*argv, "--out", str(tmp_path / "a")]) == 0
    captured = capsys.readouterr()
    assert "slabs" in captured.err and "Newton iteration" in captured.err
    assert "d=8: unique" in captured.out and "slabs" not in captured.out
    assert main([*argv, "--out", str(tmp_path / "b"), "--no-progress"]) == 0
    captured = capsys.readouterr()
    assert captured.err == "" and "d=8: unique" in captured.out


def test_nonlinear_slab_progress_changes_nothing():
    star, top = fx.sixfold_star(), {0: 2.0, 1: 2.0}
    lines: list[str] = []
    quiet = nonlinear_slab(star, 8.0, top, None)
    told = nonlinear_slab(star, 8.0, top, None, progress=lines.append)
    assert np.array_equal(told.P, quiet.P) and told.convergence == quiet.convergence
    assert told.bulk == quiet.bulk and told.status == quiet.status
    assert any(line.startswith("depth 8/8, Newton iteration") for line in lines)
    assert any("relaxation" in line for line in lines)
    assert any(line.startswith("mesh check: ") for line in lines)  # the check re-solves
    with pytest.raises(TypeError, match="progress must be callable or None, got str"):
        nonlinear_slab(star, 8.0, top, None, progress="loud")
