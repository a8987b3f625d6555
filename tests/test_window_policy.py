"""The window policy: both ends of every strength window chosen and checked (docs/tolerances.rst).

* ``fixedpoints.window.search_window`` on changes with a closed form: it stops
  where they fall below ``tol``, moves the strong end first, and gives up on a
  weak end whose change does not shrink.
* ``slow_modes`` by default equals the deep reference of every member of the
  grid (``benchmarks/window_policy.py`` wrote them to
  ``tests/data/window_policy_reference.json``: ``window="given"`` on the
  constructor's ``tol = 1e-13`` window, checked 10 and 11 levels deeper and one
  level stronger), or, where the deep window cannot be analysed, claims
  nothing; ``IN_SUITE`` members run every time (about 25 s), the rest of the
  grid with ``--runslow`` (about 10 minutes); a hypothesis test draws further
  8-fold members and computes a deep reference on the spot.
* A mode that does not converge as the weak end deepens (12-fold ``j = 1``) is
  flagged with its drift, which a deeper window confirms.
* Nothing is called converged with nothing compared.
* The quick report computes the 8-fold families whose slow modes its own
  window cannot hold.
"""

from __future__ import annotations

import functools
import importlib.util
import json
import math
import warnings
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import fixedpoints as fx
from fixedpoints.matching import stress_ratio_member
from fixedpoints.window import search_window
from response.modes import ModeRecord, SlowModes, SlowModeWarning, mode_differences, slow_modes

REFERENCE = json.loads(
    (Path(__file__).parent / "data" / "window_policy_reference.json").read_text()
)
BENCHMARK = Path(__file__).parents[1] / "benchmarks" / "window_policy.py"

#: The members run every time (the rest of the grid is marked slow, ``--runslow``): one or
#: two per behaviour, the cheapest of each (measured on the 2-core machine under load: 1.3
#: to 4.5 s each, against 1.3 to 45 s over the grid). 8-fold: the strong end that must move
#: (``j = 1``, ``p = 30``), a starting window whose slow eigenvalues are not separated
#: (``j = 3``, ``p = 1.5``), ``p = 10, 100`` and a stress-ratio member; 12-fold: the
#: drifting family (``j = 1``, flagged), the isotropic point and a member without a deep
#: reference (``j = 10``, ``p = 100``: flagged).
IN_SUITE = frozenset(
    {
        "8f-j1-p30",
        "8f-j3-p1.5",
        "8f-j3-p10",
        "8f-j1-p100",
        "8f-j5-K0.5",
        "12f-j1-p10",
        "12f-iso-p30",
        "12f-j10-p100",
    }
)


def _build(recipe: dict) -> fx.FixedPoint:
    N, j = recipe["N"], recipe["j"]
    if "K" in recipe:
        return stress_ratio_member(N, j, recipe["K"])
    return fx.isotropic(N, recipe["p"]) if j == 0 else fx.anisotropic(N, j, recipe["p"])


def _records(S) -> list[ModeRecord]:
    return [ModeRecord.of(m) for m in S]


@functools.cache
def _default(key: str) -> tuple[SlowModes, tuple[str, ...]]:
    """The default ``slow_modes`` of the grid member ``key`` and its SlowModeWarning messages,
    computed once for the grid test and the tests of single behaviours."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SlowModeWarning)
        S = slow_modes(_build(REFERENCE[key]["recipe"]))
    return S, tuple(str(w.message) for w in caught if issubclass(w.category, SlowModeWarning))


# ----------------------------------------------------------------- the search rule


def test_search_stops_where_a_geometric_change_falls_below_tol():
    """Changes ``2^(m_lo / 2)`` at the weak end (the stress of the 8-fold levels) and
    ``10^(-2^m_hi)`` at the strong end: the first window with neither above 1e-4 is
    ``m_lo = -28`` (2^-14 = 6.1e-5, where -24 gives 2.4e-4; steps of 4 from -16) and
    ``m_hi = 2`` (0.1 at 0, 0.01 at 1, 1e-4 at 2)."""
    calls = []

    def change(end, lo, hi):
        calls.append((end, lo, hi))
        return 2.0 ** (lo / 2) if end == "weak" else 10.0 ** -(2.0**hi)

    found = search_window(change, -16, 0, tol=1e-4, weak_step=4, max_levels=64)
    assert (found.m_lo, found.m_hi) == (-28, 2) and found.converged and not found.note
    assert found.weak == 2.0**-14 and found.strong == 1e-4
    # The strong end is settled before the weak end is first looked at.
    assert calls[:3] == [("strong", -16, 0), ("strong", -16, 1), ("strong", -16, 2)]


def test_search_gives_up_on_a_weak_end_that_does_not_shrink():
    """A weak change of ``0.5 (1 - 0.02 n)`` after ``n`` steps (the 12-fold ``j = 1`` modes:
    ``D`` grows by the same amount per level) shrinks by 0.98 per step; reaching 1e-3 takes
    300 more steps, beyond ``max_levels``: the search stops after the second change."""

    def change(end, lo, hi):
        return 0.5 * (1 + 0.02 * lo / 10) if end == "weak" else 0.0

    found = search_window(change, 0, 3, tol=1e-3, weak_step=10, max_levels=64)
    assert (found.m_lo, found.m_hi) == (-10, 3) and not found.converged
    assert "does not shrink fast enough" in found.note and "max_levels = 64" in found.note
    capped = search_window(
        lambda end, lo, hi: float(end == "weak"), 0, 3, tol=1e-3, weak_step=10, max_levels=20
    )
    # 4 levels, then 14; 24 would exceed the cap (checked before the stall, same change twice).
    assert (capped.m_lo, capped.m_hi) == (-10, 3) and "exceed max_levels = 20" in capped.note


def test_search_tries_both_ends_at_once_and_moves_only_what_it_may():
    """``combined``: a change of both ends at once within ``tol`` ends the search with one
    call; ``move=("strong",)``: a failing weak end is measured, not moved."""
    calls = []

    def change(end, lo, hi):
        calls.append(end)
        return 1e-5 if end == "both" else 1.0

    found = search_window(change, -5, 2, tol=1e-4, weak_step=11, max_levels=64, combined=True)
    assert calls == ["both"] and found.both == 1e-5 and found.converged
    found = search_window(
        lambda end, lo, hi: 1.0 if end == "weak" else 10.0 ** -(2.0**hi),
        -5,
        0,
        tol=1e-4,
        weak_step=11,
        max_levels=64,
        move=("strong",),
    )
    assert (found.m_lo, found.m_hi) == (-5, 2) and found.weak == 1.0 and not found.converged


def test_search_refuses_bad_arguments():
    with pytest.raises(TypeError, match="change must be callable"):
        search_window(None, 0, 3, tol=1e-3, weak_step=1, max_levels=10)
    with pytest.raises(ValueError, match="max_levels"):
        search_window(lambda e, lo, hi: 0.0, -10, 3, tol=1e-3, weak_step=1, max_levels=5)
    with pytest.raises(ValueError, match="weak_step"):
        search_window(lambda e, lo, hi: 0.0, 0, 3, tol=1e-3, weak_step=0, max_levels=10)
    with pytest.raises(ValueError, match="move"):
        search_window(lambda *a: 0.0, 0, 3, tol=1e-3, weak_step=1, max_levels=10, move=("x",))


# ----------------------------------------------------------- the default against the deep


def test_stored_references_checked_both_ends_and_match_perturbation_theory():
    """Every stored reference was compared 10 and 11 levels deeper and one level stronger; where
    its modes converged and perturbation theory applies, the fits agree with ``c_pt`` and
    ``D_pt`` (an independent route; measured at most 2e-5 absolute in ``c`` and 2e-4
    relative in ``D``)."""
    checked = 0
    for key, ref in REFERENCE.items():
        (lo, hi), *weak, strong = ref["deep_windows"]
        assert weak == [[lo - 10, hi], [lo - 11, hi]] and strong == [lo, hi + 1], key
        for mode in map(ModeRecord.from_dict, ref["modes"]):
            if mode.converged and math.isfinite(mode.D_pt) and math.isfinite(mode.D):
                assert abs(mode.c - mode.c_pt) < 1e-4, (key, mode.c, mode.c_pt)
                assert abs(mode.D / mode.D_pt - 1) < 1e-3, (key, mode.D, mode.D_pt)
                checked += 1
            if not mode.converged:
                assert mode.unconverged or not mode.resolved, key
    assert checked > 100


def _grid_params():
    for key in REFERENCE:
        marks = () if key in IN_SUITE else (pytest.mark.slow,)
        yield pytest.param(key, id=key, marks=marks)


@pytest.mark.parametrize("key", list(_grid_params()))
def test_default_slow_modes_equal_the_deep_reference(key):
    """Where the deep window has a reference, the default agrees with it; where it has none
    (its slow eigenvalues are not separated on the ladder: the 12-fold ``|zeta_j| = 1``
    families at ``p = 100``), the default claims nothing: every mode flagged, with a warning."""
    ref = REFERENCE[key]
    S, notes = _default(key)
    if "deep_error" in ref:  # where no extension could be analysed, its end is unchecked
        assert "not separated" in ref["deep_error"] and len(S) > 0, key
        assert not any(m.converged for m in S) and notes, key
        return
    assert "both" in S.window_ends or {"weak", "strong"} <= set(S.window_ends), key
    reference = [ModeRecord.from_dict(m) for m in ref["modes"]]
    assert mode_differences(_records(S), reference) == [], key


def test_the_grid_is_complete():
    """Every admissible member of the grid has a stored entry, and nothing else: the list of
    ``benchmarks/window_policy.py`` (N = 2, 3; every ``j`` the constructor accepts whose member
    is admissible, and the isotropic point, at each ``p``; the stress-ratio members at each
    ``K`` the family reaches)."""
    spec = importlib.util.spec_from_file_location("window_policy", BENCHMARK)
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    grid = script.grid([2, 3])
    assert {k: REFERENCE[k]["recipe"] for k in REFERENCE} == grid


@settings(max_examples=2, deadline=None, derandomize=True)
@given(j=st.sampled_from([1, 3, 5, 7]), p=st.floats(2.0, 20.0))
def test_default_equals_deep_window_for_random_eightfold_members(j, p):
    """Random 8-fold anisotropic members at moderate ``p`` (the isotropic point, whose windows
    cost four times more, is in the grid): the deep reference computed on the spot, on the
    window the closed form cuts at ``tol = 1e-9`` (some 30 levels deeper than the default's,
    at a third of the cost of the grid's ``1e-13``), checked as the grid's is: 10 and 11
    levels deeper and one level stronger."""
    fp = fx.anisotropic(2, j, p)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SlowModeWarning)
        S = slow_modes(fp)
        deep = slow_modes(fp.windowed(1e-9), window="given", extend=[10, 11], strong=1)
    assert deep.windows[0][0] <= S.windows[0][0] - 25
    assert mode_differences(_records(S), _records(deep)) == []


# --------------------------------------------------------------- flagged, never pretended


def test_twelvefold_j1_is_flagged_with_the_drift_a_deeper_window_confirms():
    """The 12-fold ``j = 1`` modes at ``p = 10``: ``D`` grows by a constant per weak level
    (measured 0.548 .. 2.856 per level, the same on ``m_lo = -16`` and ``-24``), so no window
    converges; the default flags every mode at the weak end and states the drift, and the
    window 10 levels beyond the last one compared continues the same line (measured within
    1e-3 of the drift)."""
    fp = fx.anisotropic(3, 1, 10.0)
    S, notes = _default("12f-j1-p10")
    assert any("drifts by up to" in n for n in notes) and not S.converged
    hi, lo_w = S.windows[0][1], S.windows[1][0]
    with pytest.warns(SlowModeWarning, match="not compared"):
        deeper = slow_modes(fp.with_window(lo_w - 10, hi), window="given", extend=(), strong=())
    for m in S:
        assert "weak" in m.unconverged and not m.converged
        assert m.D_drift > 0 and math.isfinite(m.D_drift)
        twin = min(deeper, key=lambda x: abs(x.c - m.c) + (x.side != m.side))
        assert (twin.D - m.D_windows[1]) / 10 == pytest.approx(m.D_drift, rel=1e-2)


def test_nothing_compared_is_not_converged():
    """``window="given"`` with no extension at an end leaves that end unconverged (with a
    warning); a ``max_levels`` below the starting window is refused."""
    fp = fx.anisotropic(2, 1, 10, tol=1e-6).with_window(-15, 3)
    with pytest.warns(SlowModeWarning, match="not compared with any extension"):
        S = slow_modes(fp, window="given", extend=())
    assert S.windows == ((-15, 3), (-15, 4)) and not S.converged
    assert all(m.unconverged == ("weak",) for m in S)
    with pytest.warns(SlowModeWarning, match="not compared"):
        S = slow_modes(fp, window="given", extend=(), strong=())
    assert S.windows == ((-15, 3),) and all(m.unconverged == ("weak", "strong") for m in S)
    with pytest.raises(ValueError, match="max_levels must be at least the 28 levels"):
        slow_modes(fx.anisotropic(2, 1, 10.0), max_levels=2)
    with pytest.raises(ValueError, match="strong"):
        slow_modes(fp, window="given", strong=0)
    with pytest.raises(ValueError, match="one extension step strong"):
        slow_modes(fp, strong=[1, 2])


def test_a_strong_end_cut_too_short_is_extended():
    """The 8-fold ``j = 1`` member at ``p = 30``: cut at ``m_hi = 2`` (the ``tol = 1e-4``
    window) ``M(0)`` has 4 zero modes, at ``m_hi = 3`` six (those of the constructor's deep
    window); the default moves the strong end and finds the six."""
    fp = fx.anisotropic(2, 1, 30.0)
    assert fp.windowed(1e-4).m[-1] == 2 and fp.m[-1] == 3
    S, _ = _default("8f-j1-p30")
    assert S.windows == ((-23, 3), (-34, 4)) and S.converged and len(S) == 6
    assert sum(S.zero_modes) == 6


# ------------------------------------------------------------------------- the report


@pytest.mark.parametrize("j", [1, 5])
def test_quick_report_computes_the_principal_eightfold_families(quick_report, j):
    """``--quick`` (``tol = 1e-2``) picks ``m = -11..3`` for the 8-fold ``j = 1, 5`` members,
    where no ladder separates the slow eigenvalues; the report's slow modes take the
    ``tol = 1e-4`` window, so the families are computed (the slow-mode stage failed before).
    Read from the session's one quick report (``tests/conftest.py``), whose rows are
    :func:`response.report.stages.run_family`'s."""
    _, proc, summary = quick_report
    assert proc.returncode == 0, proc.stderr[-2000:]
    (row,) = [r for r in summary["families"] if r["key"] == f"8f-j{j}"]
    assert row["status"] == "ok" and not row["stage_errors"]
    assert row["truncation"]["window"][0] == -11 and row["slow_modes"]["converged"]
    assert row["slow_modes"]["windows"] == [[-24, 3], [-26, 3], [-24, 4]]
    modes = row["slow_modes"]["modes"]
    assert len(modes) == 6 and all(m["kind"] == "hyperbolic" for m in modes)
