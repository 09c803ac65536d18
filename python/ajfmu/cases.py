"""The paper's canonical cases (control-law.md, "The canonical cases") as start values.

`start_values(law, case)` returns the controller's and the plant's start values, by FMI
name, for one of the laws ("proposed" (22), "41", "42") in case 1 or 2. Every parameter
the cases depend on is set explicitly, so that the runs do not depend on FMU defaults.
"""

import math

LAW_NUMBERS = {"proposed": 1, "41": 2, "42": 3}
LAW_LABELS = {"proposed": "proposed (22)", "41": "controller (41)", "42": "controller (42)"}

T_END = 20.0
H_CANONICAL = 1e-4
PLANT_MAX_SUBSTEP = 1e-4

# Table 1 of the paper: RMSE (x1, x2) in m. Its columns for (41) and (42) are case 2
# (control-law.md, note 6).
PAPER_TABLE1 = {
    ("proposed", 1): (0.0345, 0.0126),
    ("proposed", 2): (0.0346, 0.0127),
    ("41", 2): (0.0765, 0.0258),
    ("42", 2): (0.0517, 0.0256),
}

CIRCLE = {"circle_center": (0.33, 0.41), "circle_radius": 0.1, "circle_rate": 3.0,
          "circle_phase": 0.54}

_CASE = {
    1: {"alpha": 3.2, "Gamma_k": 2.8,
        "KT": ((1.2, 1.0), (1.2, 1.0), (1.2, 1.0))},
    2: {"alpha": 3.5, "Gamma_k": 2.5,
        "KT": ((1.2, 1.0), (2.0, 1.2), (4.0, 3.0))},
}


def _vec(name, values):
    return {f"{name}[{i + 1}]": float(v) for i, v in enumerate(values)}


def run_name(law, case):
    """The run's name as in the paper's Table 1: "proposed case 1", "controller (41) case 2"."""
    law = normalize_law(law)
    return f"proposed case {case}" if law == "proposed" else f"controller ({law}) case {case}"


def normalize_law(law):
    if isinstance(law, int):
        return {v: k for k, v in LAW_NUMBERS.items()}[law]
    law = str(law).strip("()")
    if law not in LAW_NUMBERS:
        raise ValueError(f"unknown law {law!r}: use 'proposed', '41' or '42'")
    return law


def controller_start_values(law, case):
    law = normalize_law(law)
    c = _CASE[case]
    alpha = c["alpha"]
    kv = 3.5
    sv = {"law": LAW_NUMBERS[law], "alpha": alpha, "phi": 0.11,
          "reference": 1, "velocity_source": 1,
          "circle_radius": CIRCLE["circle_radius"], "circle_rate": CIRCLE["circle_rate"],
          "circle_phase": CIRCLE["circle_phase"]}
    sv.update(_vec("circle_center", CIRCLE["circle_center"]))
    sv.update(_vec("Kr", (3.5, 3.5)))
    sv.update(_vec("K", (0.8, 0.9)))
    # (41): Kv = 3.5 I, Kp = α Kv (control-law.md, note 4)
    sv.update(_vec("Kv", (kv, kv)))
    sv.update(_vec("Kp", (alpha * kv, alpha * kv)))
    sv.update(_vec("Gamma_k", (c["Gamma_k"],) * 3))
    sv.update(_vec("Gamma_d", (0.001,) * 4))
    sv.update(_vec("Gamma_a", (0.001,) * 2))
    sv.update(_vec("phi_k_hat0", (0.26, 0.08, 0.07)))
    sv.update(_vec("phi_d_hat0", (0.0,) * 4))
    sv.update(_vec("phi_a_hat0", (-19.0, -16.0)))
    return sv


def kt_segments(case):
    """The three KT diagonals of the schedule (on [0, 5), [5, 13), [13, 20] s)."""
    return _CASE[case]["KT"]


def plant_start_values(case):
    kt0, kt1, kt2 = kt_segments(case)
    sv = {"l1": 0.31, "l2": 0.35, "lo": 0.10, "theta_o": math.pi / 4,
          "kt_source": 1, "t_KT1": 5.0, "t_KT2": 13.0, "max_substep": PLANT_MAX_SUBSTEP}
    sv.update(_vec("phi_d", (0.6278, 0.2875, 0.1162, 0.2013)))
    sv.update(_vec("theta0", (math.pi / 2, math.pi / 6)))
    sv.update(_vec("theta_dot0", (0.0, 0.0)))
    sv.update(_vec("KT0", kt0))
    sv.update(_vec("KT1", kt1))
    sv.update(_vec("KT2", kt2))
    return sv


def start_values(law, case):
    """(controller start values, plant start values) for `law` in `case` (1 or 2)."""
    return controller_start_values(law, case), plant_start_values(case)


def circle_from(controller_sv):
    """(center, radius, rate, phase) of the internal reference in controller start values."""
    return ((controller_sv["circle_center[1]"], controller_sv["circle_center[2]"]),
            controller_sv["circle_radius"], controller_sv["circle_rate"],
            controller_sv["circle_phase"])
