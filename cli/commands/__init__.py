"""The commands of ``mrptmd``, one module each: its help, its options (``add``) and its run (``run``), which turns
argv into the API's requests and prints. ``COMMANDS`` is their order in ``mrptmd --help``."""

from mrptmd.commands import (
    bench,
    calibrate,
    derive,
    design,
    export,
    identify,
    params,
    records,
    seismic,
    study,
    validate,
)

COMMANDS = (derive, validate, seismic, params, bench, study, design, calibrate, identify, export, records)
