"""mrptmd: the variable-resonance magnetorheological pendulum tuned mass damper, from Lagrangian to report.

The Python API (``mrptmd.Device``, ``mrptmd.Building``, ``mrptmd.seismic``, ``mrptmd.design``, ...) is exported
here and imported on first use, so that ``import mrptmd`` stays quick and the command line starts without it.

Subpackages (one-way layering):
    mrptmd.derivation  SymPy only: parameters, MR torque chain, gearbox, Lagrangian, linearisation, codegen.
    mrptmd.generated   machine-written by ``make derive``; NumPy and CasADi functions, no SymPy.
    mrptmd.validation  numbers: parameter checking, fits, integration, studies (imports generated only); its
                       ``api`` room is the Python API.
    mrptmd.reports     reads results and renders them; never computes physics.
"""

__version__ = "0.1.0"

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # what a type checker sees; at run time the names are imported on first use
    from mrptmd.validation.api import (
        FIGURE_5_CURRENTS_A,
        FORMS,
        LAWS,
        MODES,
        RECORDS,
        RIG_AMPLITUDE_MM,
        SITES,
        Building,
        CalibrationSpec,
        CExport,
        DesignResult,
        Device,
        DeviceForm,
        FrequencyResponse,
        IdentifyResult,
        PosteriorResult,
        Record,
        ResonanceMap,
        SeismicResult,
        Site,
        calibrate,
        design,
        export_c,
        identify,
        record,
        record_from_array,
        seismic,
        synthetic_record,
    )

__all__ = [
    "Building",
    "CalibrationSpec",
    "CExport",
    "Device",
    "DeviceForm",
    "DesignResult",
    "FIGURE_5_CURRENTS_A",
    "FORMS",
    "FrequencyResponse",
    "IdentifyResult",
    "LAWS",
    "MODES",
    "RECORDS",
    "PosteriorResult",
    "RIG_AMPLITUDE_MM",
    "Record",
    "ResonanceMap",
    "SITES",
    "SeismicResult",
    "Site",
    "calibrate",
    "design",
    "export_c",
    "identify",
    "record",
    "record_from_array",
    "seismic",
    "synthetic_record",
]


def __getattr__(name: str):
    if name in __all__:
        from mrptmd.validation import api

        return getattr(api, name)
    raise AttributeError(f"module 'mrptmd' has no attribute {name!r}")


def __dir__():
    return sorted([*globals(), *__all__])
