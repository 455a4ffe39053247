"""The hydraulic roller drive: one oil supply for all roller motors, called by both loops.

The circuit. One load-sensing pump with a pressure cut-off feeds the roller motors
through one proportional valve. By default the motors sit in **parallel** between a
supply node A and a return node B: they share one pressure difference ``Δp = p_A − p_B``
and the flow divides between them by their speeds, so that a motor cannot drive against
the other (in **series**, the head file's ``circuit: series``, motor i sits between nodes
i and i + 1: the same flow passes every motor and the supply pressure divides between
them). Each node k holds a volume ``V_k`` of oil of bulk modulus ``β`` and follows

    dp_k/dt = β/V_k · (Σ flows into k)

with the motors' displacement flows ``q_m · ω_i`` (``q_m = D_m / 2π`` [m^3/rad]) and
their internal leakage ``C_L · Δp_i`` from their upstream to their downstream node. The
valve:

* **meter-in** (to A when the command is forward, to B when it reverses): the operator's
  speed command sets the flow ``Q`` to the circuit, ``n q_m ω_cmd`` in parallel (``q_m
  ω_cmd`` in series), within the pump's flow ``Q_max``, reached as a first-order lag of
  time constant ``τ = 1 / (2π f_loop)``. The load-sensing pump delivers that flow at the
  inlet pressure plus its margin ``Δp_LS`` whatever the load, up to its cut-off
  ``p_max``: at the cut-off it destrokes (the flow not delivered costs nothing).
* **meter-out** (from the other node to tank): an orifice of the same spool, which
  passes ``|Q| · sqrt(p_out / Δp_out)``: at the commanded flow it drops ``Δp_out`` (a
  spool whose meter-out edge has the meter-in's area drops the load-sensing margin).
  The motors' return sets the outlet's back-pressure; when they are driven faster
  than the flow (the trunk overrunning a slowing command, the spool closing) it rises
  and brakes them, up to the reliefs; the throttled flow's energy is lost in the
  valve.
* **anti-cavitation check valves** at every node: no node falls below the tank level
  (gauge 0); a motor driven faster than its supply draws make-up oil from tank instead
  of pulling a vacuum. **Cross-port reliefs** hold every node at or below ``p_relief``
  (their flow is lost).

The motor's torque on its roller (feed sense) is ``T = η · q_m · Δp`` when it motors
(``ω · Δp ≥ 0``) and ``T = q_m · Δp / η`` when it pumps (driven against its pressure:
braking, or turned backwards), η the hydromechanical efficiency; over a small speed band
``PUMPING_BAND`` on the pumping side the factor passes linearly from η to 1/η, so that a
roller stopping under pressure has a continuous torque (see below).

Integration (per step ``dt``, speeds ``ω_i`` held at their start): the valve lag by its
exact exponential; each node's pressure by the step's flows (the leakage from the
start's pressures: its time constant ``V/(β C_L)`` is ~0.2 s on the reference head, so
``β C_L dt / V`` ~ 0.006 at 1 ms), the outlet's meter-out orifice implicitly (backward
Euler, solved exactly: a quadratic in ``sqrt(p)``, stable for any step although the
orifice's slope is unbounded at ``p = 0``), then the check valve, the cut-off and the
relief as bounds on the new pressure. The coupling with the rollers is semi-implicit (symplectic
Euler): the new pressures' torques act over the step. The oil column's torsional mode
``ω_n = sqrt(β q_m² / (V J))`` per motor (V its share of the node) is below ~90 rad/s
on a free roller of the reference head, ``ω_n dt ≤ 0.09`` at 1 ms; the pumping band's
torque slope ``(1/η − η) q_m p_relief / PUMPING_BAND`` (~590 N·m·s/rad) gives
``dt · slope / J`` ~ 0.5 on a free 1.2 kg·m² roller at 1 ms (stable below 2).

Books per step [J], accumulated in the circuit's ``books`` (:data:`B_INPUT` ...): the
pump's output ``(p̄_in + Δp_LS) · V_pump`` (the head's hydraulic input), of which the
load-sensing margin ``Δp_LS · V_pump``; the meter-out throttling ``p̄_out · V_out``; the
relief ``p_relief · V_relief``; the leakage ``Σ C_L Δp_i Δp̄_i dt``; the motors'
efficiency loss ``Σ (q_m Δp_i − T_i) ω_i dt`` (≥ 0 both ways); and the displaced work
``Σ q_m Δp̄_i ω_i dt`` (p̄: mean of a step's start and end). With the stored oil
``Σ V_k p_k² / 2β`` they close exactly except for the bounds' volumes booked at the
bound's pressure (relief) or at none (make-up oil from tank); the shaft work the kernels
book (``T ω_mid dt``) differs from displaced − efficiency loss by the semi-implicit
step's O(dt) term. The kernels report what remains as ``hydraulic_residual_J``.

Imports numba, math, collections and :mod:`headopt.sim.core.records` only.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from headopt.sim.core.records import new_record, record_type

__all__ = ["HYDRAULIC", "Circuit", "PUMPING_BAND", "hydraulic_config",
           "new_circuit", "hydraulic_books", "loop_time_constant", "HYDRAULIC_BOOKS",
           "SUPPLY_BOOKS",
           "valve_flow", "motor_torque", "oil_energy", "circuit_oil_energy",
           "circuit_step", "M_SPEED", "M_DP", "M_TORQUE", "M_FLOW", "M_LEAK", "S_VALVE",
           "S_PUMP_P", "S_PUMP_Q", "S_NODES", "B_INPUT", "B_MARGIN", "B_THROTTLE",
           "B_RELIEF", "B_LEAK", "B_MOTOR", "B_DISPLACED", "B_PEAK", "N_BOOKS"]

#: Speed band [rad/s] over which a motor's torque factor passes from η (motoring) to 1/η
#: (pumping). Numerical, not a property of the motor: it replaces the jump of the factor
#: at ω = 0 (a Coulomb-like loss) by a slope that a step of 1-2 ms integrates stably
#: (module docstring); 1 rad/s is 0.18 m/s of roller surface at the reference radius.
PUMPING_BAND = 1.0

#: The circuit's parameters, as the kernels read them.
HYDRAULIC = record_type(
    floats=("q_m", "eta", "p_max", "p_relief", "margin", "p_out", "q_max", "volume",
            "stiffness", "leak", "tau", "beta"),
    ints=("n_motors", "series"))
"""``q_m`` motor displacement per radian [m^3/rad]; ``eta`` hydromechanical efficiency
[-]; ``p_max`` the pump's cut-off pressure [Pa]; ``p_relief`` the cross-port reliefs'
pressure [Pa]; ``margin`` the load-sensing margin Δp_LS [Pa]; ``p_out`` the meter-out
edge's pressure drop at the commanded flow Δp_out [Pa]; ``q_max`` the pump's flow
to the circuit [m^3/s]; ``volume`` the oil volume of one node [m^3]; ``stiffness``
β/volume [Pa/m^3]; ``leak`` a motor's leakage coefficient C_L [m^3/(s Pa)]; ``tau`` the
speed loop's time constant 1/(2π f_loop) [s]; ``beta`` the oil's bulk modulus β [Pa];
``n_motors``; ``series`` 1 for motors in series, 0 in parallel."""

#: The circuit of a run: its :data:`HYDRAULIC` record (one element), its state
#: (``S_*``: valve flow, the pump's pressure and flow over the last step, then the nodes'
#: pressures), its motors (n_motors x ``M_*``: the speed the kernel writes before a step,
#: then the step's pressure difference, torque, displacement flow and leakage flow) and
#: its books (``B_*``, accumulated over the run).
Circuit = namedtuple("Circuit", ["params", "state", "motors", "books"])

S_VALVE, S_PUMP_P, S_PUMP_Q, S_NODES = range(4)
M_SPEED, M_DP, M_TORQUE, M_FLOW, M_LEAK = range(5)
B_INPUT, B_MARGIN, B_THROTTLE, B_RELIEF, B_LEAK, B_MOTOR, B_DISPLACED, B_PEAK = range(8)
N_BOOKS = 8


def loop_time_constant(loop_bandwidth: float) -> float:
    """The speed loop's time constant τ = 1 / (2π f_loop) [s] of its bandwidth [Hz].

    The valve flow's first-order lag behind the command.
    """
    return 1.0 / (2.0 * math.pi * loop_bandwidth)


def hydraulic_config(*, displacement: float, efficiency: float, cutoff_pressure: float,
                     relief_pressure: float, margin_pressure: float,
                     meter_out_pressure: float, pump_flow: float,
                     n_motors: int, series: bool, bulk_modulus: float, line_volume: float,
                     leakage: float, loop_bandwidth: float) -> np.ndarray:
    """The :data:`HYDRAULIC` record from the drive's data (SI units).

    ``displacement`` [m^3/rev]; ``pump_flow`` [m^3/s] the pump's flow to the circuit;
    ``series``: the motors in series (else in parallel); ``line_volume`` [m^3] the oil
    between valve and one motor port: a node holds that of every motor port on it (the
    supply and return nodes of ``n_motors`` motors in parallel n of them, a node in series
    one);
    ``loop_bandwidth`` [Hz].
    """
    if not meter_out_pressure > 0.0:
        raise ValueError(f"meter_out_pressure must be > 0 Pa, got {meter_out_pressure!r}")
    n = max(int(n_motors), 1)
    volume = line_volume * (1 if series else n)
    return new_record(
        HYDRAULIC, q_m=displacement / (2.0 * math.pi), eta=efficiency, p_max=cutoff_pressure,
        p_relief=relief_pressure, margin=margin_pressure, p_out=meter_out_pressure,
        q_max=pump_flow, volume=volume,
        stiffness=bulk_modulus / volume, leak=leakage,
        tau=loop_time_constant(loop_bandwidth), beta=bulk_modulus, n_motors=n,
        series=int(series))


def new_circuit(params: np.ndarray | None, n_motors: int = 1) -> Circuit:
    """A circuit at rest (all nodes at the tank level) for a :data:`HYDRAULIC` record.

    ``params=None`` gives a neutral circuit of ``n_motors`` motors for the other drives
    (the kernels take one for every drive but read it only with the hydraulic one).
    """
    if params is None:
        params = new_record(HYDRAULIC, eta=1.0, tau=1.0, volume=1.0, stiffness=1.0,
                            beta=1.0, p_out=1.0, n_motors=max(int(n_motors), 1))
    h = params[0]
    n = int(h["n_motors"])
    nodes = n + 1 if int(h["series"]) else 2
    return Circuit(params, np.zeros(S_NODES + nodes), np.zeros((n, 5)), np.zeros(N_BOOKS))


def circuit_oil_energy(circuit: Circuit) -> float:
    """The compressed oil's energy in all nodes [J] (:func:`oil_energy` summed)."""
    h = circuit.params[0]
    return float(sum(oil_energy(float(p), float(h["volume"]), float(h["beta"]))
                     for p in circuit.state[S_NODES:]))


#: The hydraulic books of every run's energy [J] (zeros for the other drives).
HYDRAULIC_BOOKS = ("hydraulic_input_J", "relief_losses_J", "leakage_losses_J",
                   "oil_energy_J", "motor_losses_J", "hydraulic_residual_J")
#: The supply's own losses, in a hydraulic run's books only: the load-sensing margin
#: and the meter-out throttling [J].
SUPPLY_BOOKS = ("margin_losses_J", "throttle_losses_J")


def hydraulic_books(circuit: Circuit | None, shaft_work: float) -> dict[str, float]:
    """The circuit's books of a run [J]; ``shaft_work`` the motors' work the kernel booked.

    The pump's output ``hydraulic_input_J`` goes to the load-sensing margin, the
    meter-out throttling, the reliefs, the leakage, the compressed oil (``oil_energy_J``
    at the run's end), the motors' efficiency loss and the shaft work; what is left,
    ``hydraulic_residual_J``, is the step's O(dt) term (module docstring). ``circuit``
    None (another drive): :data:`HYDRAULIC_BOOKS` at zero.
    """
    if circuit is None:
        return dict.fromkeys(HYDRAULIC_BOOKS, 0.0)
    b = circuit.books
    books = {"hydraulic_input_J": float(b[B_INPUT]), "relief_losses_J": float(b[B_RELIEF]),
             "leakage_losses_J": float(b[B_LEAK]), "oil_energy_J": circuit_oil_energy(circuit),
             "motor_losses_J": float(b[B_MOTOR]), "margin_losses_J": float(b[B_MARGIN]),
             "throttle_losses_J": float(b[B_THROTTLE])}
    books["hydraulic_residual_J"] = books["hydraulic_input_J"] - float(shaft_work) - sum(
        books[k] for k in ("relief_losses_J", "leakage_losses_J", "oil_energy_J",
                           "motor_losses_J", "margin_losses_J", "throttle_losses_J"))
    return {k: books[k] for k in (*HYDRAULIC_BOOKS, *SUPPLY_BOOKS)}


@njit(cache=True, inline="always")
def valve_flow(q, w_cmd, q_per_rad, q_max, tau, dt):
    """The valve flow after one step [m^3/s]: exact first-order lag towards q_per_rad·ω_cmd.

    ``q_per_rad`` [m^3/rad] the flow the circuit needs per rad/s of the command; the
    target is clipped at ±``q_max``.
    """
    target = q_per_rad * w_cmd
    if target > q_max:
        target = q_max
    elif target < -q_max:
        target = -q_max
    return target + (q - target) * math.exp(-dt / tau)


@njit(cache=True, inline="always")
def motor_torque(dp, w, q_m, eta, band):
    """A motor's torque on its roller [N m] at pressure difference ``dp`` and speed ``w``.

    ``η q_m Δp`` motoring (ω Δp ≥ 0), ``q_m Δp / η`` pumping beyond ``band`` [rad/s]
    (ω Δp < 0), linear in ω between.
    """
    s = w / band if dp >= 0.0 else -w / band
    if s >= 0.0:
        factor = eta
    elif s <= -1.0:
        factor = 1.0 / eta
    else:
        factor = eta - (1.0 / eta - eta) * s
    return factor * q_m * dp


@njit(cache=True, inline="always")
def oil_energy(p, volume, beta):
    """The compressed oil's energy in a volume [J]: V p² / (2β)."""
    return 0.5 * volume * p * p / beta


@njit(cache=True, inline="always")
def _ends(i, series):
    """The upstream and downstream nodes of motor ``i`` (feed sense)."""
    if series:
        return i, i + 1
    return 0, 1


@njit(cache=True, inline="always")
def _node_step(h, state, motors, books, k, inlet, outlet, aq, dt):
    """Node ``k``'s new pressure under the step's flows and its bounds; its books.

    ``aq`` the valve's |flow|: into ``inlet``, and the meter-out orifice's flow at its
    drop Δp_out out of ``outlet``.
    """
    n = motors.shape[0]
    series = h.series != 0
    p0 = state[S_NODES + k]
    net = 0.0
    if k == inlet:
        net += aq
    for i in range(n):
        u, d = _ends(i, series)
        through = motors[i, M_FLOW] + motors[i, M_LEAK]
        if u == k:
            net -= through
        if d == k:
            net += through
    stiff = h.stiffness
    p1 = p0 + stiff * net * dt
    v_out = 0.0
    if k == outlet and p1 > 0.0:
        # backward Euler with the orifice's outflow aq sqrt(p1 / p_out) dt: u = sqrt(p1)
        # solves u² + b u - p1 = 0
        b = stiff * dt * aq / math.sqrt(h.p_out)
        u = 2.0 * p1 / (b + math.sqrt(b * b + 4.0 * p1))
        v_out = (p1 - u * u) / stiff
        p1 = u * u
    if p1 < 0.0:  # the check valve: make-up oil from tank (at the tank level: no energy)
        p1 = 0.0
    destroke = 0.0
    if k == inlet and p1 > h.p_max:  # the pump's cut-off: flow not delivered
        destroke = min((p1 - h.p_max) / stiff, aq * dt)
        p1 -= destroke * stiff
    if p1 > h.p_relief:
        books[B_RELIEF] += h.p_relief * (p1 - h.p_relief) / stiff
        p1 = h.p_relief
    p_bar = 0.5 * (p0 + p1)
    if k == inlet:
        v_pump = aq * dt - destroke
        margin = min(h.margin, max(h.p_max - p_bar, 0.0))
        books[B_INPUT] += (p_bar + margin) * v_pump
        books[B_MARGIN] += margin * v_pump
        state[S_PUMP_P] = p_bar + margin
        state[S_PUMP_Q] = v_pump / dt
    if k == outlet:
        books[B_THROTTLE] += p_bar * v_out
    state[S_NODES + k] = p1


@njit(cache=True)
def circuit_step(c, w_cmd, dt):
    """One step of the circuit ``c`` (a :data:`Circuit`), its motors' speeds given.

    The kernel writes each motor's speed (feed sense, relative to its arm) [rad/s] in
    ``c.motors[:, M_SPEED]``; ``w_cmd`` is the commanded roller speed [rad/s]. On return
    ``c.motors`` holds each motor's pressure difference at the step's end and the torque
    it applies over the step, its displacement and leakage flows; ``c.state`` and
    ``c.books`` are advanced.
    """
    h = c.params[0]
    state, motors, books = c.state, c.motors, c.books
    n = motors.shape[0]
    series = h.series != 0
    n_nodes = state.shape[0] - S_NODES
    q0 = state[S_VALVE]
    q1 = valve_flow(q0, w_cmd, h.q_m * (1.0 if series else float(n)), h.q_max, h.tau, dt)
    state[S_VALVE] = q1
    q_step = 0.5 * (q0 + q1)
    inlet, outlet = (0, n_nodes - 1) if q_step >= 0.0 else (n_nodes - 1, 0)
    aq = abs(q_step)
    for i in range(n):
        u, d = _ends(i, series)
        dp = state[S_NODES + u] - state[S_NODES + d]
        motors[i, M_DP] = dp
        motors[i, M_FLOW] = h.q_m * motors[i, M_SPEED]
        motors[i, M_LEAK] = h.leak * dp
    for k in range(n_nodes):
        _node_step(h, state, motors, books, k, inlet, outlet, aq, dt)
    for i in range(n):
        u, d = _ends(i, series)
        w = motors[i, M_SPEED]
        dp0 = motors[i, M_DP]
        dp1 = state[S_NODES + u] - state[S_NODES + d]
        dp_bar = 0.5 * (dp0 + dp1)
        torque = motor_torque(dp1, w, h.q_m, h.eta, PUMPING_BAND)
        motors[i, M_DP] = dp1
        motors[i, M_TORQUE] = torque
        books[B_LEAK] += motors[i, M_LEAK] * dp_bar * dt
        books[B_DISPLACED] += h.q_m * dp_bar * w * dt
        books[B_MOTOR] += (h.q_m * dp1 - torque) * w * dt
        if abs(dp1) > books[B_PEAK]:
            books[B_PEAK] = abs(dp1)
