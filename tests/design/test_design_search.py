"""The design search's judging rules, each against an answer found another way: Warburton's closed forms against a
direct numerical optimum of the two-mass system's response variance, the hypervolume against a hand-computed area,
the stopping rule, the aggregation over levels and scenarios, the normalised constraints and the paired bootstrap
of the verdict; and a tiny search that meets its stopping rule stops there and says so."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import scipy.linalg
import scipy.optimize

from mrptmd.validation.design import metrics, search, verdict
from mrptmd.validation.design.comparators import modal_mass_ratio, passive_tmd, warburton_force, warburton_ground
from mrptmd.validation.design.config import load_design
from mrptmd.validation.design.run import run_design


def _response_variance(f: float, zeta: float, mu: float, ground: bool) -> float:
    """The main mass's displacement variance (relative to the ground) of an undamped unit oscillator with a TMD of
    mass ratio mu, frequency ratio f and damping ratio zeta, under unit white noise: a ground acceleration or a
    force on the main mass (Lyapunov equation)."""
    k_d, c_d = mu * f**2, 2 * zeta * mu * f
    m = np.diag([1.0, mu])
    k = np.array([[1 + k_d, -k_d], [-k_d, k_d]])
    c = np.array([[c_d, -c_d], [-c_d, c_d]])
    m_inv = np.linalg.inv(m)
    a = np.block([[np.zeros((2, 2)), np.eye(2)], [-m_inv @ k, -m_inv @ c]])
    load = -np.array([1.0, mu]) if ground else np.array([1.0, 0.0])
    b = np.concatenate([np.zeros(2), m_inv @ load])[:, None]
    return float(scipy.linalg.solve_continuous_lyapunov(a, -b @ b.T)[0, 0])


@pytest.mark.parametrize("mu", [0.02, 0.1, 0.25])
@pytest.mark.parametrize("ground", [True, False])
def test_warburtons_closed_forms_are_the_direct_optimum_of_their_own_excitation(mu, ground):
    found = scipy.optimize.minimize(
        lambda x: _response_variance(x[0], x[1], mu, ground),
        [1.0, 0.1],
        method="Nelder-Mead",
        options={"xatol": 1e-10, "fatol": 1e-15, "maxiter": 4000},
    )
    formula = warburton_ground(mu) if ground else warburton_force(mu)
    assert found.x == pytest.approx(formula, rel=1e-5)
    other = warburton_force(mu) if ground else warburton_ground(mu)
    assert abs(other[0] - formula[0]) > 0.01 * mu  # the two optima differ: a label that matters


def test_the_closed_form_tmd_is_tuned_for_ground_acceleration_on_the_design_building(tmp_path):
    path = tmp_path / "d.toml"
    path.write_text('[design]\ncontrollers = ["passive"]\n[[motions]]\nsite = "firm"\ndesign = 1\nheld_out = 1\n')
    setting = load_design(path).setting
    tmd = passive_tmd(setting, 3.0, 0.1)
    mu, f_1 = modal_mass_ratio(setting, 3.0)
    ratio, zeta = warburton_ground(mu)
    tuning = tmd["tuning"]
    assert tuning["excitation"] == "ground acceleration" and tmd["controller"] == "tmd"
    assert tuning["f_tmd_hz"] == pytest.approx(ratio * f_1, abs=1e-3) and tuning["zeta_tmd"] == pytest.approx(zeta)
    assert tuning["f_tmd_hz"] < warburton_force(mu)[0] * f_1  # tuned below the force optimum


def test_the_hypervolume_is_the_dominated_area_over_the_references(tmp_path):
    path = tmp_path / "d.toml"
    path.write_text('[design]\ncontrollers = ["passive"]\n[[motions]]\nsite = "firm"\ndesign = 1\nheld_out = 1\n')
    config = load_design(path)  # objectives p50:rms_disp_top, p90:peak_drift: ratios, referenced to 1
    front = np.array([[0.5, 0.5], [0.2, 0.8]])
    # area dominated within [0, 1]^2: 0.5 x 0.5 plus the strip of [0.2, 0.5] x [0.8, 1]
    assert search.hypervolume(config, front) == pytest.approx(0.25 + 0.3 * 0.2 + 0.0)
    assert search.hypervolume(config, np.array([[1.2, 0.5]])) == 0.0  # worse than no TMD adds nothing
    assert search.hypervolume(config, np.zeros((0, 2))) == 0.0


@dataclasses.dataclass
class _Rule:
    tolerance: float = 0.01
    patience: int = 2
    min_generations: int = 3


def test_the_stopping_rule_waits_for_min_generations_and_a_flat_history():
    rule = _Rule()
    assert not search.converged_at(rule, [0.5, 0.5])  # too few generations
    assert not search.converged_at(rule, [0.4, 0.45, 0.5])  # 11 % growth over the last 2
    assert search.converged_at(rule, [0.4, 0.5, 0.5, 0.504])  # 0.8 % over the last 2
    assert not search.converged_at(rule, [0.0, 0.0, 0.0, 0.0])  # nothing feasible yet is not convergence


def test_objectives_aggregate_over_levels_then_scenarios_and_constraints_take_the_worst_cell():
    by_cell = {"service/a": 0.2, "design/a": 0.4, "service/b": 0.6, "design/b": 1.0}
    weighted = metrics.Aggregation((("service", 3.0), ("design", 1.0)), ("a", "b"), "weighted", "median")
    # a: (3 x 0.2 + 0.4) / 4 = 0.25, b: (3 x 0.6 + 1.0) / 4 = 0.7; median of two = 0.475
    assert weighted.objective(by_cell) == pytest.approx(0.475)
    worst = metrics.Aggregation((("service", 3.0), ("design", 1.0)), ("a", "b"), "worst", "worst")
    assert worst.objective(by_cell) == 1.0
    assert metrics.constraint_value(by_cell) == 1.0
    assert np.isnan(weighted.objective({**by_cell, "design/b": float("nan")}))
    demand = metrics.aggregate("max:pendulum_angle_deg", by_cell, weighted)
    assert demand == 1.0  # a demand is judged where it is largest, whatever the objectives' rule


def test_a_constraint_is_normalised_by_its_limit():
    assert metrics.normalised_violation(30.0, 25.0) == pytest.approx(0.2)
    assert metrics.normalised_violation(0.9, 1.0) == pytest.approx(-0.1)
    assert metrics.normalised_violation(-3.0, -2.0) == pytest.approx(-0.5)  # value <= -2 holds: g <= 0
    assert metrics.normalised_violation(0.1, 0.0) == 0.1


def test_the_paired_bootstrap_finds_a_shift_and_not_noise():
    rng = np.random.default_rng(5)
    theirs = rng.uniform(0.4, 0.8, 40)
    shifted = theirs - 0.05 + rng.normal(0.0, 0.01, 40)  # ours about 5 points better on every motion
    difference, low, high = verdict.paired_difference(shifted, theirs, "p50", np.random.default_rng(0))
    assert difference == pytest.approx(5.0, abs=1.0) and 0 < low < difference < high
    assert verdict.finding(difference, low, high, scatter=1.0, margin=2.0) == "better"
    assert verdict.finding(difference, low, high, scatter=6.0, margin=2.0) == "no difference beyond the scatter"
    noise = theirs[rng.permutation(40)]
    difference, low, high = verdict.paired_difference(noise, theirs, "p50", np.random.default_rng(0))
    assert low < 0 < high
    assert verdict.finding(difference, low, high, 0.0, margin=2.0) == "no difference beyond the scatter"


def test_equivalence_is_shown_only_within_the_margin_and_the_seed_scatter():
    rng = np.random.default_rng(6)
    theirs = rng.uniform(0.4, 0.8, 40)
    alike = theirs + rng.normal(0.0, 0.002, 40)  # ours within a fraction of a point on every motion
    difference, low, high = verdict.paired_difference(alike, theirs, "p50", np.random.default_rng(0))
    assert -1.0 < low < high < 1.0
    assert verdict.finding(difference, low, high, scatter=0.5, margin=2.0) == "equivalent"
    # a seed scatter beyond the margin: another seed's design might differ by more than the margin
    assert verdict.finding(difference, low, high, scatter=3.0, margin=2.0) == "no difference beyond the scatter"
    # an interval past the margin (its lower end about -0.26 points), the seed scatter well inside it
    assert -0.5 < low < -0.2
    assert verdict.finding(difference, low, high, scatter=0.1, margin=0.2) == "no difference beyond the scatter"
    assert verdict.finding(difference, low, high, scatter=0.1, margin=0.5) == "equivalent"


def test_the_stronger_passive_tmd_of_each_cell_is_the_one_judged_against():
    def one(against, differences, findings):
        cells = [
            {"scenario": "nominal", "level": lv, "difference_pp": d, "finding": f}
            for lv, d, f in zip(("service", "design"), differences, findings, strict=True)
        ]
        return {"against": against, "objectives": [{"spec": "p50:rms_disp_top", "cells": cells}]}

    searched = one("searched", [3.0, -0.5], ["better", "no difference beyond the scatter"])
    closed = one("closed", [0.5, 1.0], ["no difference beyond the scatter", "better"])
    merged = verdict.against_stronger(searched, closed, "the stronger passive TMD")
    cells = merged["objectives"][0]["cells"]
    assert [c["against"] for c in cells] == ["closed", "searched"]
    assert [c["finding"] for c in cells] == ["no difference beyond the scatter"] * 2
    assert "do not differ" in merged["summary"]


def test_the_merged_verdict_is_better_only_where_it_is_better_than_both():
    def one(against, spec, cells):
        return {
            "against": against,
            "objectives": [
                {
                    "spec": spec,
                    "cells": [
                        {
                            "scenario": "nominal",
                            "level": level,
                            "difference_pp": d,
                            "interval_pp": [lo, hi],
                            "finding": verdict.finding(d, lo, hi, 0.0, 2.0),
                        }
                        for level, (d, lo, hi) in zip(("service", "design", "maximum"), cells, strict=True)
                    ],
                }
            ],
        }

    nan = float("nan")
    # service: better than the searched one (its difference the smaller), not shown better than the closed form (a
    # wider interval); design: better than both; maximum: the closed form's difference unknown
    searched = one("searched", "p50:rms_disp_top", [(3.0, 1.0, 5.0), (3.0, 1.0, 5.0), (3.0, 1.0, 5.0)])
    closed = one("closed", "p50:rms_disp_top", [(4.0, -1.0, 9.0), (5.0, 4.0, 6.0), (nan, nan, nan)])
    assert [c["finding"] for c in searched["objectives"][0]["cells"]] == ["better"] * 3
    merged = verdict.against_stronger(searched, closed, "the stronger passive TMD")
    cells = merged["objectives"][0]["cells"]
    assert [c["against"] for c in cells] == ["closed", "searched", "closed"]
    assert [c["finding"] for c in cells] == [
        "no difference beyond the scatter",
        "better",
        "no difference beyond the scatter",
    ]
    assert merged["summary"].endswith("in p50:rms_disp_top at design/nominal, and loses nowhere")
    # verdicts of different objectives (or cells) are not merged by their order
    with pytest.raises(ValueError, match="different objectives"):
        verdict.against_stronger(searched, one("closed", "p90:peak_drift", [(0.0, -1.0, 1.0)] * 3), "x")


SPRING_SEARCH = """\
[design]
controllers = ["passive"]
objectives = ["p50:rms_disp_top"]
population = 4
generations = 6
seeds = [1, 2]
fragility_scales = [1.0]
detuning = [1.0]
tolerance = 0.999
patience = 1
min_generations = 2

[constraints]
"max:pendulum_angle_deg" = 60.0

[baseline]
search = false

[variables]
m_p = 1.75
l_p = 0.07
r_i = 0.015
w_i = 0.01
r_o = 0.02
w_o = 0.014

[gears]
pairs = [[9, 41]]

[[motions]]
site = "firm"
design = 1
held_out = 1
seed = 100
"""


def test_a_search_that_meets_its_stopping_rule_stops_and_says_so(tmp_path: Path, client):
    path = tmp_path / "spring.toml"
    path.write_text(SPRING_SEARCH)
    config = load_design(path)
    lines: list[str] = []
    run_design(config, tmp_path / "out", client=client, log=lines.append, progress=None)
    convergence = pd.read_csv(tmp_path / "out" / "convergence.csv")
    assert sorted(set(convergence["seed"])) == [1, 2]
    for seed in (1, 2):  # tolerance 0.999: a front that did not grow a thousandfold in a generation converges
        assert list(convergence[convergence["seed"] == seed]["generation"]) == [1, 2]
        assert any(f"seed {seed}, converged at generation 2" in line for line in lines), lines
    facts = json.loads((tmp_path / "out" / "design_facts.json").read_text())
    assert facts["convergence"]["design"] == {s: {"generations": 2, "converged": True} for s in ("1", "2")}
    assert facts["baseline"] is None and not (tmp_path / "out" / "baseline.csv").exists()
    seeds = pd.read_csv(tmp_path / "out" / "seeds.csv")
    assert list(seeds["seed"]) == [1, 2] and seeds["converged"].all()
