"""The hydraulic roller drive: one definition, called by both step loops.

Each roller has its own motor of displacement ``D_m`` [m^3/rev] (``q_m = D_m / 2π``
[m^3/rad]) fed by a line of volume ``V`` filled with oil of bulk modulus ``β``. The
operator's speed command reaches the line as a flow through the valve: the valve flow
``Q`` follows ``q_m · ω_cmd``, limited to the pump's share ``Q_max``, as a first-order lag
of time constant ``τ = 1 / (2π f_loop)`` (the speed loop's bandwidth ``f_loop``). The
pressure difference across the motor obeys the oil column

    dp/dt = β/V · (Q − q_m · ω − C_L · p)

(``C_L`` leakage coefficient [m^3/(s Pa)]), cross-port relief valves hold |p| <= p_relief
(the flow they pass is lost), and the motor's torque on the roller is
``T = η · q_m · p`` (hydromechanical efficiency η), so the relief pressure sets the torque
limit ``η q_m p_relief``.

Integration (why it is stable and converges at dt = 1 ms): over a step the roller speed
``ω`` and the valve flow are held, and the oil column, a linear ODE in ``p``, is advanced by
its exact solution (the leakage term's exponential, written with ``expm1`` so that
``C_L = 0`` is the exact limit); the valve lag is advanced by its exact exponential too.
Neither update has a step limit of its own. The coupling with the roller is
semi-implicit (symplectic Euler): the kernel first advances the pressure with the speed
at the start of the step, then applies the new pressure's torque over the step. For the
oil column's torsional mode ω_n = sqrt(β q_m² / (V J)) this is stable while ω_n·dt < 2;
with the reference head's values ω_n is below ~90 rad/s on a free roller, so
ω_n·dt <= 0.09 at 1 ms (phase error ~0.03 %).

Books per step [J] (returned by :func:`hydraulic_step`): the hydraulic input ``p_mid Q
dt`` (valve side), the relief loss ``p_relief · V_relief``, the leakage loss, and the
change of the compressed oil's energy ``V/(2β) (p_new² − p²)``; what remains of the input
is the motor's displaced work ``q_m · p_mid · ω · dt``. The mechanical shaft work the
kernel books (``T ω_mid dt``) differs from the displaced work by the efficiency loss
``(1/η − 1) T ω_mid dt`` and the semi-implicit step's O(dt) discretisation term; the
kernels keep the latter as the hydraulic books' own residual.

Imports numba, math and :mod:`headopt.sim.core.records` only.
"""

from __future__ import annotations

import math

from numba import njit

from headopt.sim.core.records import new_record, record_type

__all__ = ["HYDRAULIC", "hydraulic_config", "valve_flow", "oil_column", "motor_torque",
           "hydraulic_step", "oil_energy"]

#: The hydraulic drive's parameters per roller, as the kernels read them.
HYDRAULIC = record_type(
    floats=("q_m", "eta", "p_relief", "q_max", "stiffness", "leak", "tau", "volume",
            "beta"))
"""``q_m`` motor displacement per radian [m^3/rad]; ``eta`` hydromechanical efficiency
[-]; ``p_relief`` relief pressure [Pa]; ``q_max`` the pump flow available to this motor
[m^3/s]; ``stiffness`` β/V [Pa/m^3]; ``leak`` leakage coefficient C_L [m^3/(s Pa)];
``tau`` the speed loop's time constant 1/(2π f_loop) [s]; ``volume`` the line volume V
[m^3]; ``beta`` the oil's bulk modulus β [Pa]."""


def hydraulic_config(*, displacement: float, efficiency: float, relief_pressure: float,
                     pump_flow: float, n_motors: int, bulk_modulus: float,
                     line_volume: float, leakage: float, loop_bandwidth: float):
    """The :data:`HYDRAULIC` record from the drive's data (SI units).

    ``displacement`` [m^3/rev]; ``pump_flow`` [m^3/s] is shared equally by ``n_motors``
    motors in parallel (a flow divider); ``loop_bandwidth`` [Hz].
    """
    return new_record(
        HYDRAULIC, q_m=displacement / (2.0 * math.pi), eta=efficiency,
        p_relief=relief_pressure, q_max=pump_flow / max(n_motors, 1),
        stiffness=bulk_modulus / line_volume, leak=leakage,
        tau=1.0 / (2.0 * math.pi * loop_bandwidth), volume=line_volume, beta=bulk_modulus)


@njit(cache=True, inline="always")
def valve_flow(q, w_cmd, q_m, q_max, tau, dt):
    """The valve flow after one step [m^3/s]: exact first-order lag towards q_m·ω_cmd."""
    target = q_m * w_cmd
    if target > q_max:
        target = q_max
    elif target < -q_max:
        target = -q_max
    return target + (q - target) * math.exp(-dt / tau)


@njit(cache=True, inline="always")
def oil_column(p, q, w, q_m, stiffness, leak, p_relief, dt):
    """The pressure after one step with flow ``q`` and roller speed ``w`` held.

    Returns ``(p_new, p_leak, v_relief)``: the new pressure [Pa], the mean pressure the
    leakage sees over the step [Pa] (so that ``leak * p_leak * dt`` is the leaked volume)
    and the volume passed by the relief valve [m^3] (signed like the pressure).
    """
    x = stiffness * leak * dt
    # fraction phi = (1 - exp(-x)) / x, exactly 1 at x = 0
    phi = -math.expm1(-x) / x if x > 1e-12 else 1.0 - 0.5 * x
    dp = stiffness * dt * phi * (q - q_m * w - leak * p)
    p_new = p + dp
    # the leaked volume follows from the column's balance: V/β dp = (q - q_m w - C_L p̄) dt
    p_leak = ((q - q_m * w) * dt - dp / stiffness) / (leak * dt) if leak > 0.0 else 0.0
    v_relief = 0.0
    if p_new > p_relief:
        v_relief = (p_new - p_relief) / stiffness
        p_new = p_relief
    elif p_new < -p_relief:
        v_relief = (p_new + p_relief) / stiffness
        p_new = -p_relief
    return p_new, p_leak, v_relief


@njit(cache=True, inline="always")
def motor_torque(p, q_m, eta):
    """The motor's torque on the roller [N m] at pressure ``p``."""
    return eta * q_m * p


@njit(cache=True, inline="always")
def oil_energy(p, volume, beta):
    """The compressed oil's energy in the line [J]: V p² / (2β)."""
    return 0.5 * volume * p * p / beta


@njit(cache=True, inline="always")
def hydraulic_step(p, q, w_cmd, w, dt, q_m, eta, p_relief, q_max, stiffness, leak, tau,
                   volume, beta):
    """One step of one roller's hydraulic drive.

    Parameters: the state ``p`` [Pa] and ``q`` [m^3/s] at the start of the step, the
    commanded roller speed ``w_cmd`` and the roller's speed ``w`` at the start of the step
    [rad/s], the step ``dt`` [s], then the :data:`HYDRAULIC` fields in order.

    Returns ``(p_new, q_new, torque, input_J, relief_J, leak_J, oil_J)``: the new state,
    the torque the motor applies over this step (from ``p_new``), the step's hydraulic
    input (valve side, ``p_mid q dt``), relief loss, leakage loss and change of the
    compressed oil's energy [J].
    """
    q_new = valve_flow(q, w_cmd, q_m, q_max, tau, dt)
    q_step = 0.5 * (q + q_new)
    p_new, p_leak, v_relief = oil_column(p, q_step, w, q_m, stiffness, leak, p_relief, dt)
    p_mid = 0.5 * (p + p_new)
    input_j = p_mid * q_step * dt
    relief_j = p_relief * abs(v_relief)
    leak_j = leak * p_leak * p_mid * dt
    oil_j = oil_energy(p_new, volume, beta) - oil_energy(p, volume, beta)
    return (p_new, q_new, motor_torque(p_new, q_m, eta), input_j, relief_j, leak_j, oil_j)
