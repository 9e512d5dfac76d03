"""The controller study on the building: records x amplitude scales x controllers (``controller_comparison.csv``).

Controllers: no TMD, passive-off (0 A), passive-on (1.8 A), the paper's STFT controller (Eq. 20-24), the
amplitude-aware controller (the same transform, I(f, A) from ``current_law``), and the best constant current for
that record and scale (a one-dimensional search on the 5th-floor RMS displacement, the quantity of the paper's
El Centro headline): the upper bound a passive setting reaches. Scales multiply the calibrated shaker gain.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import scipy.optimize

from mrptmd.base.errors import InputError
from mrptmd.validation.building import identification, simulation
from mrptmd.validation.building.controllers import AmplitudeAwareController, StftController
from mrptmd.validation.device import current_law
from mrptmd.validation.device.forms import PUBLISHED
from mrptmd.validation.published import claims, layout
from mrptmd.validation.published.registry import load_published_tables

CONTROLLERS = ("no_tmd", "passive_off", "passive_on", "paper_stft", "amplitude_aware", "best_constant")
SCALES = (0.25, 0.5, 1.0, 2.0)
COMPARISON_COLUMNS = ("record", "scale", "controller", "quantity", "floor", "value")
SEARCH_OBJECTIVE = ("rms_disp_mm", 5)
SEMI_ACTIVE_STAND_INS = ("paper_stft", "amplitude_aware", "best_constant")


def _objective(run) -> float:
    quantity, floor = SEARCH_OBJECTIVE
    return float(simulation.floor_metrics(run)[quantity][floor - 1])


def best_constant_current(record, p, similitude, grid_step_a: float = 0.1, device=PUBLISHED) -> tuple[float, int]:
    """The constant current minimising the 5th-floor RMS displacement: a grid, then Brent around its best point.

    The response is not unimodal in the current (a detuned stiff pendulum can have a second, shallower minimum),
    so the grid finds the basin and the bounded search only polishes it. Returns (current [A], runs made).
    """
    grid = np.round(np.arange(0.0, 3.0 + grid_step_a / 2, grid_step_a), 6)

    def objective(current):
        run = simulation.simulate(
            record, simulation.CONSTANT_CURRENT, p, similitude, current_a=float(current), device=device
        )
        return _objective(run)

    values = [objective(c) for c in grid]
    best = int(np.argmin(values))
    low, high = grid[max(best - 1, 0)], grid[min(best + 1, grid.size - 1)]
    result = scipy.optimize.minimize_scalar(
        objective,
        bounds=(low, high),
        method="bounded",
        options={"xatol": 0.005},
    )
    if result.fun <= values[best]:
        return float(result.x), grid.size + int(result.nfev)
    return float(grid[best]), grid.size + int(result.nfev)


# When the device study has not written its map into the same folder: a coarse one, enough for the law.
FALLBACK_MAP = current_law.COARSE_MAP


def current_law_for(out_dir: Path, log=print):
    """I(f, A) from the device study's map in ``out_dir`` (``amplitude_map.csv``), else from a coarse map."""
    from mrptmd.validation.device import amplitude_map, current_law

    path = out_dir / "amplitude_map.csv"
    if path.exists():
        return current_law.fit(pd.read_csv(path))
    log("[controllers] no amplitude map from the device study here: mapping a coarse one for the current law")
    return current_law.fit(amplitude_map.resonance_map(*FALLBACK_MAP, log=lambda *_: None))


def _rows(record_name, scale, controller, run, p, baseline) -> list[tuple]:
    return [(record_name, scale, controller, *row) for row in simulation.metric_rows(run, p, baseline)]


def run_controller_study(
    loaded, p, similitude, law, scales=SCALES, grid_step_a=0.1, log=print, device=PUBLISHED
) -> dict:
    """Every record x scale x controller on one building; returns the comparison, best currents and traces."""
    for scale in scales:
        if not (np.isfinite(scale) and scale > 0):
            raise InputError(f"scale {scale!r}: must be finite and > 0")
    paper = StftController()
    aware = AmplitudeAwareController(law=law)
    rows, best, traces = [], [], []
    for name, record in loaded.items():
        for scale in scales:
            sim = replace(similitude, amplitude_factor=similitude.amplitude_factor * scale)
            runs = {
                "no_tmd": simulation.simulate(record, "no_tmd", p, sim),
                "passive_off": simulation.simulate(record, "passive_off", p, sim, device=device),
                "passive_on": simulation.simulate(record, "passive_on", p, sim, device=device),
                "paper_stft": simulation.simulate(record, "semi_active", p, sim, paper, device=device),
                "amplitude_aware": simulation.simulate(record, "semi_active", p, sim, aware, device=device),
            }
            current, evaluations = best_constant_current(record, p, sim, grid_step_a, device)
            runs["best_constant"] = simulation.simulate(
                record, simulation.CONSTANT_CURRENT, p, sim, current_a=current, device=device
            )
            best.append({"record": name, "scale": scale, "current_A": current, "runs": evaluations})
            baseline = simulation.benchmark_responses(runs["no_tmd"], p)
            for controller in CONTROLLERS:
                rows += _rows(name, scale, controller, runs[controller], p, baseline)
            if scale == 1.0:
                for controller in ("paper_stft", "amplitude_aware"):
                    run = runs[controller]
                    traces.append(
                        pd.DataFrame(
                            {
                                "record": name,
                                "controller": controller,
                                "t_s": run.estimate_t,
                                "estimate_hz": run.estimate_hz,
                                "estimate_mm": 1000 * run.estimate_displacement_m,
                                "current_A": np.interp(run.estimate_t, run.t, run.current),
                            }
                        )
                    )
            log(f"[controllers] {name} x{scale:g}: best constant current {current:.2f} A ({evaluations} runs)")
    return {
        "comparison": pd.DataFrame(rows, columns=list(COMPARISON_COLUMNS)),
        "best_constant": pd.DataFrame(best),
        "traces": pd.concat(traces, ignore_index=True) if traces else pd.DataFrame(),
    }


def write_controller_study(out_dir: Path, loaded, calibrated: dict, scales=SCALES, grid_step_a=0.1, log=print):
    """The study on the calibrated building (``seismic_study``'s ``calibrated_building``) into ``out_dir``.

    The amplitude-aware controller's law comes from the device study's map in the same folder when it is there.
    """
    p = identification.vector_of(calibrated)
    similitude = replace(simulation.Similitude(), amplitude_factor=calibrated["amplitude_factor"])
    log(f"[controllers] {len(loaded)} records x {len(scales)} scales x {len(CONTROLLERS)} controllers")
    study = run_controller_study(loaded, p, similitude, current_law_for(out_dir, log), scales, grid_step_a, log)
    study["comparison"].to_csv(out_dir / "controller_comparison.csv", index=False)
    study["best_constant"].to_csv(out_dir / "controller_best_constant.csv", index=False)
    study["traces"].to_csv(out_dir / "controller_traces.csv", index=False)
    if 1.0 in scales:
        published = load_published_tables()
        controller_claims(study["comparison"], published).to_csv(out_dir / "controller_claims.csv", index=False)
        all_tables_layout(study["comparison"]).to_csv(out_dir / "controller_tables.csv", index=False)
    facts = {"controller_scales": list(scales), "constant_current_step_a": grid_step_a}
    (out_dir / "controller_facts.json").write_text(json.dumps(facts, indent=1, sort_keys=True))
    return study


def tables_layout(comparison: pd.DataFrame, controller: str, scale: float = 1.0) -> pd.DataFrame:
    """One controller in the semi-active column of Tables 1-4, with the paper's reductions."""
    cells = comparison[(comparison["scale"] == scale) & (comparison["floor"] != "all")]
    wide = cells.pivot_table(index=["record", "quantity", "floor"], columns="controller", values="value").reset_index()
    wide["floor"] = wide["floor"].astype(int)
    return layout.tables(wide.assign(semi_active=wide[controller]))


def _per_semi_active(make) -> pd.DataFrame:
    """``make(controller)`` for each controller that can stand in the semi-active column, one frame, named."""
    frames = []
    for controller in SEMI_ACTIVE_STAND_INS:
        table = make(controller)
        table.insert(0, "controller", controller)
        frames.append(table)
    return pd.concat(frames, ignore_index=True)


def all_tables_layout(comparison: pd.DataFrame, scale: float = 1.0) -> pd.DataFrame:
    """Tables 1-4 once per controller that can stand in the semi-active column."""
    return _per_semi_active(lambda controller: tables_layout(comparison, controller, scale))


def controller_claims(comparison: pd.DataFrame, published: pd.DataFrame, scale: float = 1.0) -> pd.DataFrame:
    """The headline claims with each controller in the semi-active column (at the records' published scale)."""
    return _per_semi_active(lambda controller: claims.evaluate(tables_layout(comparison, controller, scale), published))
