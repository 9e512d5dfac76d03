"""What ``make validate`` runs, in order, into one results folder: the device study, then (with the records) the
seismic study, the controller study, the model-form study and the mechanism study, then the provenance.

Every size that differs between the reference run and ``--quick`` is in ``PipelineSettings``; nothing else
knows about quick mode. The report is built from the results folder by ``mrptmd.reports`` (which the command
line calls after this): this layer writes numbers only.
"""

from __future__ import annotations

import json
import time
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path

from mrptmd.validation.building import calibration
from mrptmd.validation.building.records import NO_RECORDS
from mrptmd.validation.numerics.calibration import Search
from mrptmd.validation.parameters import parameter_vector
from mrptmd.validation.studies import (
    controller_study,
    mechanism_study,
    model_form_study,
    robustness,
    seismic_study,
    synthetic_study,
)
from mrptmd.validation.studies.cluster import local_client
from mrptmd.validation.studies.device_study import DeviceStudyConfig, run_device_study
from mrptmd.validation.studies.provenance import write_provenance


@dataclass(frozen=True)
class PipelineSettings:
    """The sizes of one validation run (``reference()`` is the run the report is judged on)."""

    device: DeviceStudyConfig = field(default_factory=DeviceStudyConfig)
    calibration_evaluations: int = calibration.MAX_EVALUATIONS  # per start
    controller_scales: tuple[float, ...] = controller_study.SCALES
    constant_current_step_a: float = 0.1
    model_form_search: Search = model_form_study.SEARCH
    model_form_map_currents: tuple[float, ...] | None = None  # None: the study's own grid
    model_form_map_amplitudes_mm: tuple[float, ...] | None = None
    model_form_controller_scales: tuple[float, ...] | None = None  # None: the controller study's scales
    mechanisms: mechanism_study.StudySettings = field(default_factory=mechanism_study.StudySettings)
    quick: bool = False

    @classmethod
    def reference(cls) -> PipelineSettings:
        return cls()

    @classmethod
    def quick_look(cls) -> PipelineSettings:
        """Coarse grids and short searches: the same pipeline in about 20 s, not the reference run."""
        return cls(
            device=DeviceStudyConfig.quick(),
            calibration_evaluations=60,
            controller_scales=(0.5, 1.0),
            constant_current_step_a=0.25,
            model_form_search=Search(evaluations=8, screen=2, refine=1),
            model_form_map_currents=(0.0, 1.0, 2.0, 3.0),
            model_form_map_amplitudes_mm=(1.0, 10.0),
            model_form_controller_scales=(1.0,),
            mechanisms=mechanism_study.StudySettings(
                Search(evaluations=8, screen=2, refine=1),
                profile_evaluations=3,
                starts=1,
                evidence=None,
                predictive_draws=0,
                cross_validation=False,
            ),
            quick=True,
        )

    @property
    def lowest_frequency_hz(self) -> float:
        return self.device.f_min


class _StageClock:
    """Wall time of each study of the run, for the report's Timing section (``stage_timing.json``)."""

    def __init__(self):
        self.rows = []

    @contextmanager
    def __call__(self, stage: str):
        started = time.perf_counter()
        yield
        self.rows.append({"stage": stage, "seconds": round(time.perf_counter() - started, 3)})


def run_pipeline(results: Path, settings: PipelineSettings, overrides: dict, records: dict, folder, log=print) -> dict:
    """Every study into ``results``; ``records`` are the loaded records (empty: the device half only)."""
    clock = _StageClock()
    with clock("device study"):
        run_device_study(results, replace(settings.device, overrides=overrides), log=log)
    facts = {}
    if records:
        with clock("seismic study"):
            facts["seismic"] = seismic_study.run_seismic_study(
                results, folder, calibration_evaluations=settings.calibration_evaluations, loaded=records, log=log
            )
        calibrated = facts["seismic"]["calibrated_building"]
        with clock("controller study"):
            controller_study.write_controller_study(
                results, records, calibrated, settings.controller_scales, settings.constant_current_step_a, log
            )
        # One cluster for the studies' independent fits, started once (its workers load the compiled cores once).
        with local_client() as client:
            _fit_studies(results, settings, records, folder, calibrated, client, clock, facts, log)
    else:
        log(NO_RECORDS)
        with clock("synthetic seismic study"):
            synthetic_study.write_synthetic_study(results, log)
    # JSON, not CSV: every CSV of a run is the same bytes for the same inputs, and wall times are not.
    (results / "stage_timing.json").write_text(json.dumps(clock.rows, indent=1))
    write_provenance(
        results / "provenance.json",
        parameter_vector=parameter_vector(overrides),
        records=records,
        settings={"quick": settings.quick, "overrides": overrides},
    )
    return facts


def _fit_studies(results, settings, records, folder, calibrated, client, clock, facts, log):
    """The model-form and mechanism studies, their fits as tasks on ``client``."""
    with clock("model-form study"):
        facts["model_forms"] = model_form_study.write_model_form_study(
            results,
            records,
            calibrated,
            search=settings.model_form_search,
            map_currents=settings.model_form_map_currents,
            map_amplitudes_mm=settings.model_form_map_amplitudes_mm,
            controller_scales=settings.model_form_controller_scales,
            calibration_evaluations=settings.calibration_evaluations,
            log=log,
            client=client,
        )
    with clock("mechanism study"):
        facts["mechanisms"] = mechanism_study.write_mechanism_study(
            results, folder, calibrated, settings.mechanisms, client=client, log=log
        )
    # Each study again under another Sobol design and difference step: do its conclusions move with the optimiser?
    if facts["model_forms"]:  # the study ran (it needs El Centro and Mexico City)
        with clock("model-form study, robustness run"):
            facts["model_form_robustness"] = robustness.model_form_robustness(
                results, records, calibrated, settings.model_form_search, client=client, log=log
            )
    with clock("mechanism study, robustness run"):
        facts["mechanism_robustness"] = robustness.mechanism_robustness(
            results, folder, calibrated, settings.mechanisms, client=client, log=log
        )
