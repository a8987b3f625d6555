"""Tests of the "more directions" tools: stress-ratio members and the sparse slow-mode solver.

Tolerances from measured errors, with a margin of 50-100: the sparse and
dense solvers agree on the 8-fold ``j = 1`` member to ``|dc| = 5.5e-13``,
``|dD|/D = 2.2e-9``, and on the 8-fold isotropic point (a Jordan block at
``k = 0``) to ``|dc| = 2.1e-8``, ``|db|/b = 4.2e-8``.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import fixedpoints as fx
from fixedpoints.families import normal_form
from fixedpoints.linear import transport
from fixedpoints.matching import RATIO_RTOL, stress_ratio, stress_ratio_member
from fixedpoints.neutral import neutral_manifold
from response.modes import SPARSE_MIN_SIZE, perturbative_modes, slow_modes
from response.modes.branches import choose_solver

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _stress_ratio_by_hand(fp: fx.FixedPoint) -> float:
    """``sigma_xx / sigma_zz`` summed directly from the closed form on a deep window."""
    m = np.arange(-200, 40)
    with np.errstate(over="ignore", under="ignore"):
        P = np.exp(fp.log_density(m))
    f = fp.star.xi ** m.astype(float)
    theta = (np.arange(1, fp.star.n_dirs + 1) - 0.5) * np.pi / (fp.star.n_dirs / 2)
    load = P @ f
    return float(np.sum(np.sin(theta) ** 2 * load) / np.sum(np.cos(theta) ** 2 * load))


@pytest.mark.parametrize(("N", "j", "ratio"), [(2, 1, 0.5), (3, 2, 0.3), (6, 1, 0.7), (10, 1, 0.5)])
def test_member_has_the_requested_stress_ratio(N, j, ratio):
    fp = stress_ratio_member(N, j, ratio)
    assert fp.admissible and fp.params["q0"] == 1.0 and fp.params["x0"] > 0
    assert abs(stress_ratio(fp) - ratio) <= RATIO_RTOL
    # An independent route: the stress summed by hand over 240 levels (measured 3e-16).
    assert _stress_ratio_by_hand(fp) == pytest.approx(ratio, abs=1e-12)


def test_member_at_p_squared_is_the_same_state_one_level_down():
    """``(p^2, 1, x0) = (p, 2, 2 x0)``, and the integer rescaling ``(q0, x0) -> (2 q0, zeta x0)``
    (Socolar 2003, Eqs. 3.13, ``nu = 1``) is the shift ``m -> m + 1``: the member matched at
    ``p^2`` must be the one at ``p`` moved one level, ``x0 -> zeta x0 / 2``."""
    a, b = stress_ratio_member(3, 1, 0.5, p=10.0), stress_ratio_member(3, 1, 0.5, p=100.0)
    assert b.params["x0"] == pytest.approx(a.params["zeta"] * a.params["x0"] / 2, rel=1e-10)
    m = np.arange(-30.0, 5.0)
    np.testing.assert_allclose(b.log_density(m), a.log_density(m + 1), rtol=1e-10, atol=1e-12)


def test_members_matched_at_unrelated_p_are_close_but_distinct():
    """A non-integer shift of the ladder is no symmetry: K-matched members at p = 3 and 30 have
    normal forms (continuous nu) that differ by 4e-4 in p, not by rounding."""
    a, b = (normal_form(stress_ratio_member(3, 1, 0.5, p=p)).fixed_point for p in (3.0, 30.0))
    rel = abs(a.params["p"] / b.params["p"] - 1)
    assert 1e-5 < rel < 1e-2


def test_stress_ratio_member_validates_its_input():
    with pytest.raises(TypeError, match="ratio"):
        stress_ratio_member(2, 1, "0.5")
    with pytest.raises(ValueError, match="ratio must be > 0"):
        stress_ratio_member(2, 1, -0.5)
    with pytest.raises(ValueError, match="isotropic"):
        stress_ratio_member(2, 1, 1.0)
    with pytest.raises(ValueError, match=r"N must be an integer >= 2"):
        stress_ratio_member(1, 1, 0.5)
    with pytest.raises(ValueError, match="p must be > 1"):
        stress_ratio_member(2, 1, 0.5, p=0.5)
    # j = 1 only lowers K: a request above 1 names the reachable range
    with pytest.raises(ValueError, match=r"ratio must lie between 0\.17\d* and 1"):
        stress_ratio_member(2, 1, 2.0)
    # j = 2 of the 8-fold model has zeta = 0: not admissible anywhere
    with pytest.raises(ValueError, match="not admissible"):
        stress_ratio_member(2, 2, 0.5)


def _agree(Sd, Ss, c_abs: float, rate_rel: float) -> None:
    assert len(Sd) == len(Ss)
    for a, b in zip(Sd.modes, Ss.modes, strict=True):
        assert (a.kind, a.side, a.subnetwork) == (b.kind, b.side, b.subnetwork)
        assert abs(a.c - b.c) <= c_abs
        for x, y in ((a.D, b.D), (a.b, b.b)):
            assert math.isnan(x) == math.isnan(y)
            if not math.isnan(x):
                assert abs(x - y) <= rate_rel * abs(x)
        assert a.converged == b.converged


#: A short ladder keeps these comparisons cheap; both solvers see the same one.
LADDER = {"k_max": 1e-2, "k_min": 1e-5, "n_k": 8}


def test_sparse_solver_agrees_with_dense_eightfold_j1():
    fp = fx.anisotropic(2, 1, 10, tol=1e-6).with_window(-15, 3)
    Sd = slow_modes(fp, window="given", extend=3, solver="dense", **LADDER)
    Ss = slow_modes(fp, window="given", extend=3, solver="sparse", **LADDER)
    assert Sd.solvers == ("dense", "dense") and Ss.solvers == ("sparse", "sparse")
    _agree(Sd, Ss, c_abs=1e-10, rate_rel=1e-7)


def test_sparse_solver_agrees_with_dense_at_a_jordan_block():
    """8-fold isotropic: dim ker A0^2 > dim ker A0, elliptic modes; the sparse path falls back
    to a dense decomposition where its residuals fail, and still agrees."""
    fp = fx.isotropic(2, 10, tol=1e-3)
    Sd = slow_modes(fp, window="given", extend=2, solver="dense", **LADDER)
    Ss = slow_modes(fp, window="given", extend=2, solver="sparse", **LADDER)
    assert {m.kind for m in Ss} == {"elliptic"}
    _agree(Sd, Ss, c_abs=1e-6, rate_rel=2e-6)


def test_solver_switch():
    assert slow_modes(fx.sixfold(2.0)).solvers == ("dense",)
    T = transport(fx.anisotropic(2, 1, 10, tol=1e-6))
    small, big = np.arange(SPARSE_MIN_SIZE - 1), np.arange(SPARSE_MIN_SIZE)
    assert (choose_solver(T, small, "auto"), choose_solver(T, big, "auto")) == ("dense", "sparse")
    assert choose_solver(T, big, "dense") == "dense"
    assert choose_solver(T, small, "sparse") == "sparse"
    assert choose_solver(transport(fx.sixfold(2.0)), big, "auto") == "dense"  # horizontal chains
    with pytest.raises(ValueError, match="horizontal"):
        slow_modes(fx.sixfold(2.0), solver="sparse")
    with pytest.raises(ValueError, match="solver must be"):
        slow_modes(fx.sixfold(2.0), solver="arpack")


def _pt_modes(fp: fx.FixedPoint) -> list[tuple[float, float]]:
    """``(c, D)`` of every slow mode by degenerate perturbation theory on ``ker M(0)``
    (no ``k`` ladder, no fit), over all sub-networks."""
    T = transport(fp)
    M0, M1, M2 = T.expansion()
    dims = [b.zero_modes for b in neutral_manifold(fp).per_subnetwork]
    out = []
    for sub, dim in zip(T.subnetworks, dims, strict=True):
        ix = np.ix_(sub, sub)
        c, D = perturbative_modes(M0[ix], M1[ix], M2[ix], dim)
        out += list(zip(c.tolist(), D.tolist(), strict=True))
    return out


def _pt_D(fp: fx.FixedPoint, c: float) -> float:
    return min(_pt_modes(fp), key=lambda m: abs(m[0] - c))[1]


def test_headline_eightfold_j1_diffusion_converges_in_the_window():
    """findings.rst: at N = 2 (K = 0.5) every slow mode is hyperbolic with a D converged in the
    window (ladder fits: D = 0.9194, 1.610, 1.604 at c = 0.660, 0.041, 0.709). Perturbation
    theory on two windows ten levels apart gives the same D to 1e-4."""
    fp = stress_ratio_member(2, 1, 0.5)
    for lo in (-23, -33):
        w = fp.with_window(lo, int(fp.m[-1]))
        for c, D in ((0.6604, 0.9194), (0.04057, 1.6097), (0.7086, 1.6037)):
            assert _pt_D(w, c) == pytest.approx(D, rel=1e-3)


def test_headline_twelvefold_j1_diffusion_grows_linearly_with_weak_levels():
    """findings.rst: at N = 3 (K = 0.5) the hyperbolic mode c = 0.0167 has a D that grows by 0.762
    per weak level added (ladder fits on m_lo = -15 .. -55: 11.14, 14.95, ..., 41.61). The same
    law from perturbation theory, with no ladder and no fit: equal increments (to 4e-6)."""
    fp = stress_ratio_member(3, 1, 0.5)
    los = (-15, -25, -35)
    D = [_pt_D(fp.with_window(lo, 4), 0.0167) for lo in los]
    steps = np.diff(D) / 10.0
    assert steps == pytest.approx([0.7617, 0.7617], rel=1e-3)
    assert abs(steps[1] / steps[0] - 1) < 1e-4  # measured 4e-6
    assert D[0] == pytest.approx(11.141, rel=1e-3)


def test_isotropic_slow_modes_are_those_of_an_isotropic_elastic_half_plane():
    """findings.rst: the 12-fold isotropic state (p = 10) has four slow modes per sub-network, all
    elliptic with |b| = 1.000 and c ~ 0: lambda = -|k| (top) and +|k| (bottom), each twice,
    the double roots of isotropic plane elasticity (Flamant's e^{-|k| z} (1 + |k| z)); two
    Jordan blocks at k = 0 are the double roots' k -> 0 limit. Measured: ||b| - 1| <= 2.1e-6,
    |c| <= 1e-5, converged between m_lo = -19 and -29."""
    S = slow_modes(fx.isotropic(3, 10.0))
    assert S.classification == "elliptic" and S.converged
    assert S.zero_modes == (4, 4) and not any(S.semisimple)
    for m in S.modes:
        assert m.kind == "elliptic"
        assert abs(abs(m.b) - 1.0) < 2e-5 and abs(m.c) < 1e-4
        assert (m.b > 0) == (m.side == "top")


def test_sixteen_fold_j1_is_mixed_with_measured_powers():
    """findings.rst: the 16-fold j = 1 member at K = 0.5 has one hyperbolic mode (c = 0.00671,
    D = 3.446) and two elliptic pairs (b = 0.760, 1.058) per side, converged in the window;
    the powers of |Re lambda| ~ k^p measured on the ladder are 1.988 and 1.0007, 1.0023."""
    S = slow_modes(stress_ratio_member(4, 1, 0.5))
    assert S.classification == "mixed" and S.converged
    top = sorted(S.top, key=lambda m: m.c)
    kinds = [m.kind for m in top if m.c >= 0]
    assert kinds == ["hyperbolic", "elliptic", "elliptic"]
    hyp = next(m for m in top if m.kind == "hyperbolic" and m.c > 0)
    assert hyp.c == pytest.approx(0.006709, abs=1e-5)
    assert hyp.D == pytest.approx(3.4458, rel=1e-3)
    assert abs(hyp.power - 2) < 0.03
    for m in top:
        if m.kind == "elliptic":
            assert abs(m.power - 1) < 0.01


def test_study_script_scan_runs(tmp_path):
    """``examples/directions_study.py --scan --quick`` writes its table; the 8-fold j = 1 rows
    carry the three perturbative modes on every window."""
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / "directions_study.py"), "--scan", "--quick"]
        + ["--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    rows = [
        r for r in (tmp_path / "scan-quick_table.md").read_text().splitlines() if "| j1 | 2 |" in r
    ]
    assert len(rows) == 3
    assert all("0.6604: 0.9194" in r and "3 (3,), 3 (3,)" in r for r in rows)
