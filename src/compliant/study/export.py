"""A verified gain schedule as code a real-time controller runs (seed 000, §2.6.1).

Two targets, written by :func:`export_schedule` (``compliant study export``):

- ``ros2``: a ros2_control-style YAML parameter file holding the law, its range of validity, the
  sample time and the units;
- ``c``: a dependency-free C99 header and source implementing the scheduled admittance.

The law (:class:`~compliant.study.GainSchedule`, eq. 2.29 with G_e = G_o/β, §2.5.2): at the
compliance C of the end-effector port along the schedule's axis (m/N, eq. 2.36),

    g = backoff · (intercept + slope · C),   τ = max(τ₀ + τ₁ · C, τ_min),
    v_d = g/(τ s + 1) · (F_o − F_e/β),

refused (no output) where C lies outside the range of validity (with the relative slack of
1e-9 of :meth:`GainSchedule.gain`), is not finite, or g ≤ 0. It runs at the sample time T as
the library's discrete regulators do (:class:`~compliant.simulate.DiscreteSystem`, Tustin):
with u = F_o − F_e/β and k = 2τ/T,

    v_k = (g (u_k + u_{k−1}) − (1 − k) v_{k−1}) / (1 + k),

the bilinear transform of g/(τ s + 1) in direct form; when C changes between samples the
coefficients of the current sample act on the stored u_{k−1} and v_{k−1}.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Literal

from compliant.errors import ScheduleError
from compliant.study.schedule import GainSchedule
from compliant.study.store import atomic_write

__all__ = ["EXPORT_FORMATS", "RANGE_SLACK", "export_schedule"]

#: Targets of :func:`export_schedule`.
EXPORT_FORMATS = ("ros2", "c")
#: Relative slack of the range check, as :meth:`GainSchedule.gain` applies it.
RANGE_SLACK = 1e-9


def _number(x: float) -> str:
    """A double written so that it reads back to the same bits (C and YAML)."""
    return repr(float(x))


def _parameters(
    schedule: GainSchedule, sample_time: float, amplification: float
) -> dict[str, float | str]:
    lo, hi = schedule.compliance_range
    return {
        "axis": schedule.axis,
        "sample_time": sample_time,
        "amplification": amplification,
        "backoff": schedule.backoff,
        "intercept": schedule.intercept,
        "slope": schedule.slope,
        "time_constant": schedule.time_constant,
        "time_constant_slope": schedule.time_constant_slope,
        "min_time_constant": schedule.min_time_constant,
        "compliance_min": lo,
        "compliance_max": hi,
    }


_LAW = (
    "gain = backoff * (intercept + slope * compliance); time_constant = max(time_constant "
    "+ time_constant_slope * compliance, min_time_constant); v_d = gain / (time_constant * s "
    "+ 1) * (F_o - F_e / amplification), Tustin at sample_time; refused outside "
    "[compliance_min, compliance_max]"
)
_UNITS = {
    "sample_time": "s",
    "amplification": "1",
    "backoff": "1",
    "intercept": "m/(N*s)",
    "slope": "(m/(N*s))/(m/N)",
    "time_constant": "s",
    "time_constant_slope": "s/(m/N)",
    "min_time_constant": "s",
    "compliance_min": "m/N",
    "compliance_max": "m/N",
    "force": "N",
    "velocity": "m/s",
}


def _ros2(values: dict[str, float | str], source: str) -> str:
    lines = [
        f"# Verified admittance gain schedule (seed 000, §2.6.1), from {source}.",
        "# Written by compliant study export; the law below is the one compliant verified.",
        "compliant_admittance_schedule:",
        "  ros__parameters:",
        f'    law: "{_LAW}"',
    ]
    for name, value in values.items():
        text = f'"{value}"' if isinstance(value, str) else _number(value)
        unit = f"  # {_UNITS[name]}" if name in _UNITS else ""
        lines.append(f"    {name}: {text}{unit}")
    lines.append("    units:")
    lines += [f'      {name}: "{unit}"' for name, unit in _UNITS.items()]
    return "\n".join(lines) + "\n"


def _c_header(values: dict[str, float | str], source: str) -> str:
    macros = "\n".join(
        f"#define COMPLIANT_{name.upper()} {_number(v)} /* {_UNITS[name]} */"
        for name, v in values.items()
        if not isinstance(v, str)
    )
    return f"""/* Verified admittance gain schedule (seed 000, section 2.6.1), from {source}.
 * Written by compliant study export. C99, no dependency beyond the C library.
 *
 * At the compliance C (m/N) of the end-effector port along {values["axis"]}:
 *   gain = BACKOFF * (INTERCEPT + SLOPE * C)                                  m/(N s)
 *   tau  = max(TIME_CONSTANT + TIME_CONSTANT_SLOPE * C, MIN_TIME_CONSTANT)    s
 *   v_d  = gain / (tau s + 1) * (F_o - F_e / AMPLIFICATION), Tustin at SAMPLE_TIME
 * A compliance outside [COMPLIANCE_MIN, COMPLIANCE_MAX] (relative slack 1e-9), not finite,
 * or with gain <= 0 is refused: the functions return COMPLIANT_OUT_OF_RANGE and leave their
 * outputs and the state unchanged.
 */
#ifndef COMPLIANT_SCHEDULE_H
#define COMPLIANT_SCHEDULE_H

{macros}

typedef enum {{ COMPLIANT_OK = 0, COMPLIANT_OUT_OF_RANGE = 1 }} compliant_status;

/* Previous input u = F_o - F_e / AMPLIFICATION (N) and output v_d (m/s). */
typedef struct {{
    double input;
    double velocity;
}} compliant_admittance;

/* Zero state (the regulator at rest). */
void compliant_admittance_reset(compliant_admittance *state);

/* The scheduled gain (m/(N s)) and time constant (s) at a compliance (m/N). */
compliant_status compliant_schedule(double compliance, double *gain, double *time_constant);

/* One sample: operator and environment forces (N) in, the velocity command (m/s) out. */
compliant_status compliant_admittance_step(compliant_admittance *state, double compliance,
                                           double force_operator, double force_environment,
                                           double *velocity);

#endif
"""


_C_SOURCE = """/* The scheduled admittance of compliant_schedule.h; see the header for the law. */
#include "compliant_schedule.h"

#include <math.h>

void compliant_admittance_reset(compliant_admittance *state)
{
    state->input = 0.0;
    state->velocity = 0.0;
}

compliant_status compliant_schedule(double compliance, double *gain, double *time_constant)
{
    const double slack = %(slack)s * (COMPLIANT_COMPLIANCE_MAX > 1e-300 ? COMPLIANT_COMPLIANCE_MAX
                                                                       : 1e-300);
    double g, tau;
    if (!isfinite(compliance) || compliance < COMPLIANT_COMPLIANCE_MIN - slack
        || compliance > COMPLIANT_COMPLIANCE_MAX + slack) {
        return COMPLIANT_OUT_OF_RANGE;
    }
    g = COMPLIANT_BACKOFF * (COMPLIANT_INTERCEPT + COMPLIANT_SLOPE * compliance);
    tau = COMPLIANT_TIME_CONSTANT + COMPLIANT_TIME_CONSTANT_SLOPE * compliance;
    if (tau < COMPLIANT_MIN_TIME_CONSTANT) {
        tau = COMPLIANT_MIN_TIME_CONSTANT;
    }
    if (!(g > 0.0) || !(tau > 0.0)) {
        return COMPLIANT_OUT_OF_RANGE;
    }
    *gain = g;
    *time_constant = tau;
    return COMPLIANT_OK;
}

compliant_status compliant_admittance_step(compliant_admittance *state, double compliance,
                                           double force_operator, double force_environment,
                                           double *velocity)
{
    double g, tau, k, u, v;
    if (compliant_schedule(compliance, &g, &tau) != COMPLIANT_OK) {
        return COMPLIANT_OUT_OF_RANGE;
    }
    k = 2.0 * tau / COMPLIANT_SAMPLE_TIME;
    u = force_operator - force_environment / COMPLIANT_AMPLIFICATION;
    v = (g * (u + state->input) - (1.0 - k) * state->velocity) / (1.0 + k);
    state->input = u;
    state->velocity = v;
    *velocity = v;
    return COMPLIANT_OK;
}
"""


def export_schedule(
    schedule: GainSchedule,
    out: str | Path,
    target: Literal["ros2", "c"],
    *,
    sample_time: float = 1e-3,
    amplification: float | None = None,
    source: str = "a compliant gain schedule",
) -> list[Path]:
    """Write a schedule for a controller: a ROS 2 parameter file or C99 code.

    Parameters
    ----------
    schedule : GainSchedule
        The verified schedule (:func:`~compliant.study.verify_gain_schedule`).
    out : str or Path
        Folder for the files (created if missing).
    target : {"ros2", "c"}
        ``ros2``: ``compliant_schedule.yaml``; ``c``: ``compliant_schedule.h`` and
        ``compliant_schedule.c``.
    sample_time : float
        Controller period T (s), > 0; 1 ms (the KUKA LWR's FRI period) by default.
    amplification : float, optional
        β (dimensionless, > 0); the schedule's own by default (the study's).
    source : str
        Where the schedule came from, for the files' headers.

    Returns
    -------
    list of Path
        The files written.

    Raises
    ------
    ScheduleError
        On an unknown target, a sample time that is not a positive finite number, or no
        amplification (neither in the schedule nor given).
    """
    if target not in EXPORT_FORMATS:
        raise ScheduleError(f"target must be one of {EXPORT_FORMATS}, got {target!r}")
    if isinstance(sample_time, bool) or not (
        isinstance(sample_time, int | float) and math.isfinite(sample_time) and sample_time > 0
    ):
        raise ScheduleError(
            f"sample_time must be a positive number of seconds, got {sample_time!r}"
        )
    beta = schedule.amplification if amplification is None else amplification
    if beta is None:
        raise ScheduleError(
            "the schedule does not state its amplification β (written by an older version): "
            "give it (--amplification, the study's [study] amplification)"
        )
    if isinstance(beta, bool) or not (isinstance(beta, int | float) and math.isfinite(beta)):
        raise ScheduleError(f"amplification must be a finite number > 0, got {beta!r}")
    if beta <= 0:
        raise ScheduleError(f"amplification must be > 0, got {beta!r}")
    values = _parameters(schedule, float(sample_time), float(beta))
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    if target == "ros2":
        files = {"compliant_schedule.yaml": _ros2(values, source)}
    else:
        files = {
            "compliant_schedule.h": _c_header(values, source),
            "compliant_schedule.c": _C_SOURCE % {"slack": _number(RANGE_SLACK)},
        }
    written = []
    for name, text in files.items():
        path = folder / name
        atomic_write(path, lambda f, t=text: f.write(t.encode("utf-8")))
        written.append(path)
    return written
