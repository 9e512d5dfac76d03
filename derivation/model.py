"""Assemble the generated modules from the derivation: what ``make derive`` writes, and in what order."""

from __future__ import annotations

from functools import cache

import sympy as sp

from . import gearbox, lagrangian, linearise, mr_torque
from .codegen import Arg, Function, Module, param_arg
from .parameters import PARAM_NAMES
from .symbols import P, current, gearbox_torque, slip_sign, theta_s_s, thp_s, thpd_s, xa_s, xad_s, xg_ddot

STATE_NAMES = ("x_a", "theta_p", "xd_a", "thetad_p")
COORDINATE_NAMES = ("x_a", "theta_p")
STICK_INPUT_NAMES = ("xg_ddot", "theta_s")
SLIP_INPUT_NAMES = ("xg_ddot", "I", "slip_sign")
SLIP_LINEAR_INPUT_NAMES = ("xg_ddot", "T_GB")

Q_ARG = Arg("q", (xa_s, thp_s), "coordinates (x_a [m], theta_p [rad])")
QD_ARG = Arg("qd", (xad_s, thpd_s), "speeds (xd_a [m/s], thetad_p [rad/s])")
I_ARG = Arg("current", (current,), "damper current I [A], fitted range 0-3 A", scalar=True)
STICK_U = Arg("u", (xg_ddot, theta_s_s), "inputs (xg_ddot [m/s^2], theta_s [rad])")
TORQUE_U = Arg("u", (xg_ddot, gearbox_torque), "inputs (xg_ddot [m/s^2], T_GB [N*m])")
SLIP_U = Arg("u", (xg_ddot, current, slip_sign), "inputs (xg_ddot [m/s^2], I [A], slip_sign [+1/-1])")


def _with_yield_torque(expr):
    """Replace the T_y,p placeholder by the MR chain, Eq. 1-5 referred through the gearbox."""
    return expr.subs(gearbox.T_yp, gearbox.pendulum_yield_torque(current))


def mr_torque_module() -> Module:
    p = param_arg()
    stages = mr_torque.chain(current)
    units = {
        "flux_inner": "B_i(I) [T], Eq. 1",
        "flux_outer": "B_o(I) [T], Eq. 2",
        "field_inner": "H(B_i(I)) [kA/m], Eq. 3",
        "field_outer": "H(B_o(I)) [kA/m], Eq. 3",
        "yield_stress_inner": "tau_y(H_i) [Pa], Eq. 4",
        "yield_stress_outer": "tau_y(H_o) [Pa], Eq. 4",
        "damper_yield_torque": "T_MR,y(I) [N*m], Eq. 5",
    }
    functions = [Function(name, units[name], (I_ARG, p), (expr,), (name,)) for name, expr in stages.items()]
    functions.append(
        Function(
            "pendulum_yield_torque",
            "T_y,p(I) = T_MR,y(I)*N_R/(N_R+N_S) [N*m]: yield torque seen by the pendulum (Eq. 7, 17)",
            (I_ARG, p),
            (gearbox.pendulum_yield_torque(current),),
            ("T_yp",),
        )
    )
    functions.append(
        Function(
            "pendulum_stiffness",
            "k_p = k_t*(N_R/N_S)^2 [N*m/rad]: spring stiffness seen by the pendulum (Eq. 16)",
            (p,),
            (gearbox.pendulum_stiffness(),),
            ("k_p",),
        )
    )
    return Module(
        "mr_torque",
        "The MR damper current-to-torque chain (Eq. 1-5) and the gearbox-referred element constants.",
        {"STATE_NAMES": (), "INPUT_NAMES": ("I",), "PARAM_NAMES": PARAM_NAMES},
        functions,
    )


def _energy_functions(mode: str, u_arg: Arg) -> list[Function]:
    p = param_arg()
    kinetic = lagrangian.plain(lagrangian.kinetic_energy_relative())
    potential = lagrangian.plain(lagrangian.potential_energy(mode))
    return [
        Function(
            "kinetic_energy",
            "T of Eq. 11, velocities relative to the ground [J]",
            (Q_ARG, QD_ARG, p),
            (kinetic,),
            ("T",),
        ),
        Function(
            "potential_energy",
            "V: gravity, frame coupling and (stick) gearbox spring [J]",
            (Q_ARG, u_arg, p),
            (potential,),
            ("V",),
        ),
    ]


def _linear_functions(mode: str) -> list[Function]:
    p = param_arg()
    m_lin, c_lin, k_lin, g_lin = linearise.second_order(mode)
    a, b = linearise.state_space(mode)
    return [
        Function(
            "linear_second_order",
            "M_lin*qdd + C_lin*qd + K_lin*q = G*u about rest (Eq. 18-19)",
            (p,),
            (m_lin, c_lin, k_lin, g_lin),
            ("M", "C", "K", "G"),
        ),
        Function(
            "linear_state_space",
            "xd = A*x + B*u with x in STATE_NAMES order, u in LINEAR_INPUT_NAMES",
            (p,),
            (a, b),
            ("A", "B"),
        ),
    ]


def stick_module() -> Module:
    p = param_arg()
    mass, forcing = lagrangian.equations("stick")
    functions = [
        Function("mass_matrix", "M(q, p) of M*qdd = F, damper sticking (Eq. 14-16)", (Q_ARG, p), (mass,), ("M",)),
        Function(
            "forcing",
            "F(q, qd, u, p) of M*qdd = F, damper sticking (Eq. 14-16)",
            (Q_ARG, QD_ARG, STICK_U, p),
            (forcing,),
            ("F",),
        ),
        Function(
            "gearbox_torque",
            "T_GB = k_p*(theta_p - theta_s) on the pendulum [N*m] (Eq. 16)",
            (Q_ARG, STICK_U, p),
            (gearbox.stick_torque(thp_s, theta_s_s),),
            ("T_GB",),
        ),
        *_energy_functions("stick", STICK_U),
        *_linear_functions("stick"),
    ]
    return Module(
        "device_stick",
        "MR-PTMD equations of motion with the MR damper sticking (pre-yield): spring engaged.",
        {
            "STATE_NAMES": STATE_NAMES,
            "COORDINATE_NAMES": COORDINATE_NAMES,
            "INPUT_NAMES": STICK_INPUT_NAMES,
            "LINEAR_INPUT_NAMES": STICK_INPUT_NAMES,
            "PARAM_NAMES": PARAM_NAMES,
        },
        functions,
    )


def slip_module() -> Module:
    p = param_arg()
    mass, forcing = lagrangian.equations("slip")
    functions = [
        Function("mass_matrix", "M(q, p) of M*qdd = F, damper slipping (Eq. 14, 15, 17)", (Q_ARG, p), (mass,), ("M",)),
        Function(
            "forcing",
            "F(q, qd, u, p) of M*qdd = F, damper slipping (Eq. 14, 15, 17)",
            (Q_ARG, QD_ARG, SLIP_U, p),
            (_with_yield_torque(forcing),),
            ("F",),
        ),
        Function(
            "forcing_with_torque",
            "F(q, qd, u, p) with the gearbox torque T_GB itself as input (Eq. 14-15); either mode's F follows",
            (Q_ARG, QD_ARG, TORQUE_U, p),
            (forcing.subs(slip_sign * gearbox.T_yp, gearbox_torque),),
            ("F",),
        ),
        Function(
            "forcing_with_torque_paper_q2",
            "As forcing_with_torque, but with the paper's Q_2 = -xg_ddot*m_p*l_p (Section 3.1, no cos(theta_p))",
            (Q_ARG, QD_ARG, TORQUE_U, p),
            (
                lagrangian.implicit_form(lagrangian.paper_form_residual("slip"))[1].subs(
                    slip_sign * gearbox.T_yp, gearbox_torque
                ),
            ),
            ("F",),
        ),
        Function(
            "gearbox_torque",
            "T_GB = slip_sign*T_y,p(I) on the pendulum [N*m] (Eq. 17)",
            (SLIP_U, p),
            (_with_yield_torque(gearbox.slip_torque(slip_sign)),),
            ("T_GB",),
        ),
        *_energy_functions("slip", SLIP_U),
        *_linear_functions("slip"),
    ]
    return Module(
        "device_slip",
        "MR-PTMD equations of motion with the MR damper slipping (post-yield): constant yield torque.",
        {
            "STATE_NAMES": STATE_NAMES,
            "COORDINATE_NAMES": COORDINATE_NAMES,
            "INPUT_NAMES": SLIP_INPUT_NAMES,
            "LINEAR_INPUT_NAMES": SLIP_LINEAR_INPUT_NAMES,
            "PARAM_NAMES": PARAM_NAMES,
        },
        functions,
    )


RIGID_Q_ARG = Arg("q", (thp_s,), "coordinates (theta_p [rad]); the frame moves with the ground (x_a = 0)")
RIGID_QD_ARG = Arg("qd", (thpd_s,), "speeds (thetad_p [rad/s])")


def rigid_module() -> Module:
    p = param_arg()
    functions = []
    for ground_forcing, suffix, note in (("exact", "", ""), ("paper", "_paper_q2", ", with the paper's Q_2 (no cos)")):
        mass, forcing = lagrangian.rigid_equations(ground_forcing)
        if not suffix:
            functions.append(
                Function(
                    "mass_matrix",
                    "M(q, p) of M*qdd = F, frame rigidly coupled to the ground",
                    (RIGID_Q_ARG, p),
                    (mass,),
                    ("M",),
                )
            )
        functions.append(
            Function(
                f"forcing_with_torque{suffix}",
                f"F(q, qd, u, p) of M*qdd = F with the gearbox torque T_GB as input{note}",
                (RIGID_Q_ARG, RIGID_QD_ARG, TORQUE_U, p),
                (forcing,),
                ("F",),
            )
        )
    m_lin, c_lin, k_lin, g_lin = linearise.rigid_second_order()
    functions.append(
        Function(
            "linear_second_order",
            "M*qdd + C*qd + K*q = G*u about rest, u = (xg_ddot, T_GB) (gearbox spring not in K)",
            (p,),
            (m_lin, c_lin, k_lin, g_lin),
            ("M", "C", "K", "G"),
        )
    )
    return Module(
        "device_rigid",
        "MR-PTMD with the frame rigidly coupled to the ground (x_a = 0): the pendulum alone, T_GB as input.",
        {
            "STATE_NAMES": ("theta_p", "thetad_p"),
            "COORDINATE_NAMES": ("theta_p",),
            "INPUT_NAMES": ("xg_ddot", "T_GB"),
            "PARAM_NAMES": PARAM_NAMES,
        },
        functions,
    )


def building_module() -> Module:
    from . import building
    from .parameters import BUILDING_PARAM_NAMES, BUILDING_PARAMETERS

    extra = tuple(building.BUILDING_SYMBOLS[b.name] for b in BUILDING_PARAMETERS)
    p = Arg("p", tuple(P[n] for n in PARAM_NAMES) + extra, "building parameter vector in PARAM_NAMES order (SI units)")
    q = Arg("q", building.Q_PLAIN, "coordinates (u_1..u_5 [m] relative to the ground, theta_p [rad])")
    qd = Arg("qd", building.QD_PLAIN, "speeds (ud_1..ud_5 [m/s], thetad_p [rad/s])")
    u = Arg("u", (xg_ddot, gearbox_torque), "inputs (xg_ddot [m/s^2], T_GB [N*m])")
    mass, forcing = building.equations()
    m_lin, c_lin, k_lin, g_lin = building.linear_matrices()
    friction = Arg(
        "friction",
        (building.JOINT_FRICTION, building.SLIP_SPEED),
        "joint friction (F_j [N] per storey, v_j [m/s] its regularising drift rate)",
    )
    functions = [
        Function(
            "mass_matrix", "M(q, p) of M*qdd = F for the building with the MR-PTMD on floor 5", (q, p), (mass,), ("M",)
        ),
        Function(
            "joint_friction_forces",
            "generalised forces of a Coulomb friction F_j*tanh(drift rate/v_j) at every storey (added to F)",
            (qd, friction),
            (building.joint_friction_forces(),),
            ("Q_j",),
        ),
        Function(
            "forcing_with_torque",
            "F(q, qd, u, p) with the gearbox torque T_GB as input",
            (q, qd, u, p),
            (forcing,),
            ("F",),
        ),
        Function(
            "linear_second_order",
            "M*qdd + C*qd + K*q = G*u about rest (gearbox spring not in K)",
            (p,),
            (m_lin, c_lin, k_lin, g_lin),
            ("M", "C", "K", "G"),
        ),
    ]
    return Module(
        "building",
        "The 5-storey scale building with the MR-PTMD frame on floor 5 (Section 4.1), gearbox torque as input.",
        {
            "STATE_NAMES": tuple(s.name for s in building.Q_PLAIN + building.QD_PLAIN),
            "COORDINATE_NAMES": tuple(s.name for s in building.Q_PLAIN),
            "INPUT_NAMES": ("xg_ddot", "T_GB"),
            "PARAM_NAMES": BUILDING_PARAM_NAMES,
        },
        functions,
    )


def device_forms_module() -> Module:
    from . import device_forms

    p = param_arg()
    q = Arg(
        "q",
        device_forms.FORM_SYMBOLS,
        "form parameters (kappa [-], T_0 [N*m], k_c [N*m/rad], n_BW [-], b [rad], c_a [N*m*s/rad],"
        " c_b [N*m*s/(rad*A)])",
    )
    z = Arg("z", (device_forms.normalised_torque,), "normalised element torque z = T/T_y,p [-]", scalar=True)
    e = Arg("e", (device_forms.deflection,), "element deflection theta_p - theta_s with the play [rad]", scalar=True)
    k_e = Arg(
        "k_e", (device_forms.element_stiffness,), "element stick stiffness at the pendulum [N*m/rad]", scalar=True
    )
    gap = Arg("b", (device_forms.gap,), "half-width of the gear play at the pendulum [rad]", scalar=True)
    theta_p = sp.Symbol("theta_p", real=True)
    sign, t_y = sp.Symbol("s", real=True), sp.Symbol("T_yp", positive=True)
    theta_arg = Arg("theta_p", (theta_p,), "pendulum angle [rad]", scalar=True)
    sign_arg = Arg("s", (sign,), "sign of the deflection, +1 or -1", scalar=True)
    t_y_arg = Arg("T_yp", (t_y,), "yield torque at the pendulum [N*m]", scalar=True)
    theta_s0 = sp.Symbol("theta_s0", real=True)
    dz = sp.Symbol("dz", real=True)
    crept = device_forms.crept_slider()
    creep_args = (
        Arg("theta_s0", (theta_s0,), "slider angle at the start of the step [rad]", scalar=True),
        Arg("dz", (dz,), "engaged deflection dz(e) at the start of the step [rad]", scalar=True),
        Arg("lambda_c", (device_forms.creep_rate_symbol,), "pre-yield creep rate [1/s]", scalar=True),
        Arg("h_s", (device_forms.duration,), "step length [s]", scalar=True),
    )
    functions = [
        Function(
            "scaled_yield_torque",
            "kappa*T_y,p(I) + T_0 [N*m]: the torque-scale form's yield torque",
            (I_ARG, q, p),
            (device_forms.scaled_yield_torque(),),
            ("T_yp",),
        ),
        Function(
            "compliant_stiffness",
            "k_p*k_c,p/(k_p + k_c,p) [N*m/rad]: stick stiffness with a carrier spring k_c (pre-yield compliance)",
            (q, p),
            (device_forms.compliant_stiffness(),),
            ("k_eff",),
        ),
        Function(
            "bouc_wen_loading_rate",
            "dz/du = 1 - |z|^n while loading: the Bouc-Wen element (beta = gamma = 1/2)",
            (z, q),
            (device_forms.bouc_wen_loading_rate(),),
            ("dz_du",),
        ),
        Function(
            "engaged_deflection",
            "dz(e) = e - clip(e, -b, b) [rad]: the spring's share of the deflection with the gear play (a dead zone)",
            (e, gap),
            (device_forms.engaged_deflection(),),
            ("dz",),
        ),
        Function(
            "slider_at_yield",
            "theta_s with the engaged element at yield, k_e*(|e| - b) = T_y,p, deflection of sign s [rad]",
            (theta_arg, sign_arg, t_y_arg, k_e, gap),
            (device_forms.slider_at_yield(theta_p, t_y).subs(sp.Symbol("s", real=True), sign),),
            ("theta_s",),
        ),
        Function(
            "creep_rate",
            "lambda = k_e/(c_a + c_b*I) [1/s]: the Maxwell pre-yield element's relaxation rate",
            (I_ARG, k_e, q),
            (device_forms.creep_rate(),),
            ("lambda_c",),
        ),
        Function(
            "crept_slider",
            "theta_s after a step h with the pendulum held: theta_s0 + dz*(1 - exp(-lambda*h)) [rad]",
            creep_args,
            (crept,),
            ("theta_s",),
        ),
    ]
    return Module(
        "device_forms",
        "Candidate device laws: torque scale, pre-yield compliance, Bouc-Wen hysteresis, gear backlash, Maxwell creep.",
        {"FORM_PARAM_NAMES": device_forms.FORM_PARAM_NAMES, "PARAM_NAMES": PARAM_NAMES},
        functions,
    )


def all_modules() -> list[Module]:
    """Every generated module, derived once per process (the derivation reads only the source tree)."""
    return list(_all_modules())


@cache
def _all_modules() -> tuple[Module, ...]:
    from .codegen import parameter_module
    from .equations_report import equations_module

    return (
        parameter_module(),
        mr_torque_module(),
        stick_module(),
        slip_module(),
        rigid_module(),
        building_module(),
        device_forms_module(),
        equations_module(),
    )
