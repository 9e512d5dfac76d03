"""The device forms' names and the constants each takes: plain data, so that a parameter file's [form] is checked
without loading the forms' CasADi functions (``forms`` runs them)."""

import math

FORMS = (
    "published",
    "torque_scale",
    "compliance",
    "bouc_wen",
    "torque_scale_compliance",
    "backlash",
    "rate_dependent",
    "backlash_torque_scale",
    "backlash_rate_dependent",
)
LAWS = ("jenkin", "bouc_wen")
_SCALE = ("kappa", "torque_offset_nm")
_CREEP = ("creep_damping_nms", "creep_damping_nms_per_a")
# The constants each form has: a constant set away from its default on a form without it is refused, so that a form
# runs as its name says (a "published" form with a play would run as backlash).
FORM_CONSTANTS = {
    "published": (),
    "torque_scale": _SCALE,
    "compliance": ("carrier_stiffness_nm_per_rad",),
    "bouc_wen": ("exponent",),
    "torque_scale_compliance": (*_SCALE, "carrier_stiffness_nm_per_rad"),
    "backlash": ("gap_rad",),
    "rate_dependent": _CREEP,
    "backlash_torque_scale": ("gap_rad", *_SCALE),
    "backlash_rate_dependent": ("gap_rad", *_CREEP),
}


def form_constants(form) -> dict[str, float]:
    """A form's own constants (``FORM_CONSTANTS``) that a file can hold: all but those at an infinite "none" (a
    default stiffness or dashpot, which no parameter file, design fact or TOML value takes)."""
    values = {name: float(getattr(form, name)) for name in FORM_CONSTANTS[form.name]}
    return {name: value for name, value in values.items() if math.isfinite(value)}
