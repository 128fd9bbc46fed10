"""The stepping API of the physics core: a :class:`Simulator` advanced tick by tick.

:class:`slide_sim.core.run.Run` drives it for every entry point, so that a trajectory does
not depend on who steps it.  A brake command is held constant over each step (zero-order
hold); the actuator lag ``brake.time_constant`` acts on it inside the step, solved exactly.
"""

import math
import time

import numpy as np

from slide_sim.core import cable_readout, loads, readout
from slide_sim.core import devices as dev
from slide_sim.core import dynamics as dyn
from slide_sim.core import extremes as xt
from slide_sim.core import integrator as itg
from slide_sim.core.brake_input import ALLOWED as ALLOWED_COMMAND
from slide_sim.core.brake_input import BrakeFault, valid_command
from slide_sim.core.catenary import N_WARM
from slide_sim.core.initial_conditions import solve_initial
from slide_sim.core.integration_error import IntegrationError
from slide_sim.core.loads import DeviceReading
from slide_sim.core.params import LIVE_PHYSICS, Params, lateral_model, total_weight
from slide_sim.core.state import State
from slide_sim.core.wind import wind_at


class Simulator:
    """A trolley with a hanging body on an elastic cable, stepped under a brake command.

    >>> sim = Simulator(Params())
    >>> sim.step(0.01, brake_command=0.0)
    >>> round(sim.t, 2)
    0.01

    Parameters marked ``live`` in the declaration table take effect on :meth:`update`;
    the others (geometry, masses, initial state) on the next :meth:`reset`.
    """

    def __new__(cls, params: Params | None = None):
        # Several riders on one line (dispatch.count > 1): the fleet's simulator, with the
        # same API and per-rider read-outs (core/fleet_sim.py); one rider: this class.
        if cls is Simulator and params is not None and params['dispatch.count'] > 1:
            from slide_sim.core.fleet_sim import FleetSimulator
            return FleetSimulator(params, rest_point)
        return super().__new__(cls)

    def __init__(self, params: Params):
        self._next = params
        self.state = State(self)  # the named view; reads the arrays live
        self.reset()

    # One rider on the line: the per-rider API of several riders (core/fleet_sim.py).
    rider_count = 1

    @property
    def riders(self) -> tuple:
        """The riders' states: this one's (as ``FleetSimulator.riders``)."""
        return (self.state,)

    def released(self, i: int = 0) -> bool:
        """Whether rider i has left the platform: the one rider has, from t = 0."""
        if i != 0:
            raise IndexError(f'rider {i}: this line carries one rider (rider 0)')
        return True

    @property
    def brake_forces(self) -> tuple:
        return (self.brake_force,)

    # --- set-up -----------------------------------------------------------------------
    def reset(self, params: Params | None = None) -> None:
        """Re-solve the initial state (equations 12, 13b) and restart time at 0."""
        params = params if params is not None else self._next
        f0, t0 = solve_initial(params)  # raises before anything changes
        self._params = self._next = params
        self._P = dyn.pack(params)
        # The planar model unless something pushes across the line: then the
        # lateral degrees of freedom are appended to the state (dynamics.N_Y3).
        self.lateral = lateral_model(params)
        n = dyn.N_Y3 if self.lateral else dyn.N_Y
        self._y = np.zeros(n)
        self._y[dyn.Y_A] = params['initial.position']
        self._y[dyn.Y_F] = f0
        self._y[dyn.Y_TH] = params['initial.angle']
        if self.lateral:
            self._y[dyn.Y_PH] = params['initial.lateral_angle']
        self._K = itg.work_array(n)
        self._dy = np.empty(n)
        self._U = np.array([0.0, 0.0, params['brake.time_constant'], 0.0])
        self._t = 0.0
        self.initial_tension = t0
        self._ctl = np.zeros(itg.N_C)
        self._ctl[itg.C_RTOL] = params['integrator.rtol']
        self._ctl[itg.C_ATOL] = params['integrator.atol']
        self._ctl[itg.C_MAX_STEPS] = params['integrator.max_steps']
        self._ext = xt.new_extremes()
        tension = dyn.rhs(0.0, self._y, self._P, self._U, self._dy)
        self._ctl[itg.C_TENSION] = tension
        self._start_ride(tension)
        self._e0 = float(dyn.energy(self._y, self._P))
        self._brake_fault = BrakeFault(params)
        self._readings = np.zeros((dev.N_DEV, dev.N_R))
        self._out = np.zeros(readout.N_OUT)
        self._warm = np.zeros(N_WARM)
        self._take_tick_values()

    def _start_ride(self, tension: float) -> None:
        """Fold the state now as the first point of the ride's read-outs."""
        starts = np.empty(dev.N_DEV)
        dev.device_starts(self._P, starts)
        xt.start(self._ext, self._t, self._y, self._dy, tension, self._P, starts)

    def _take_tick_values(self) -> None:
        # What every tick reads of the parameters in force, read once per change of them
        # (reset, update): a Params lookup costs about as much as a tenth of a tick.
        p = self._params
        self._max_force = p['brake.max_force']
        self._tau = p['brake.time_constant']
        self._max_steps = p['integrator.max_steps']
        self._fault_free = self._brake_fault.inert

    def set_velocity(self, u: float, v: float) -> None:
        """Give the trolley the velocity (u, v) now, m/s (an entry speed into the devices).

        The energy balance and the run's extremes restart from this state.
        """
        self._y[dyn.Y_U] = u
        self._y[dyn.Y_V] = v
        self._ext = xt.new_extremes()
        tension = dyn.rhs(self._t, self._y, self._P, self._U, self._dy)
        self._ctl[itg.C_TENSION] = tension
        self._start_ride(tension)
        self._e0 = float(dyn.energy(self._y, self._P)) + self.dissipated_work()

    def update(self, params: Params) -> None:
        """Apply the live parameters of ``params`` now; keep the rest for the next reset."""
        self._next = params
        self._params = self._params.replace({n: params[n] for n in LIVE_PHYSICS})
        self._P[:] = dyn.pack(self._params)
        self._U[dyn.U_TAU] = self._params['brake.time_constant']
        self._take_tick_values()
        self._ctl[itg.C_TENSION] = dyn.rhs(self._t, self._y, self._P, self._U, self._dy)

    # --- stepping ---------------------------------------------------------------------
    def step(self, dt: float, brake_command: float = 0.0, stop_at_arrival: bool = False) -> bool:
        """Advance by ``dt`` seconds with ``brake_command`` newtons held over the step.

        The command must be finite and >= 0; above ``brake.max_force`` it is clamped.
        Returns True if the run stopped at the arrival (only with ``stop_at_arrival``), in
        which case ``t`` is the arrival time.  Raises :class:`IntegrationError` when the step
        cannot be completed, leaving the last good state in place.
        """
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ValueError(f'dt = {dt!r} s: a step must be a finite time > 0')
        return self.step_to(self._t + dt, brake_command, stop_at_arrival)

    def step_to(self, t_end: float, brake_command: float = 0.0,
                stop_at_arrival: bool = False, ticks: int = 1) -> bool:
        """Advance to the time ``t_end`` (> t); otherwise as :meth:`step`.

        ``ticks`` is how many ticks the interval stands for (one call over an open-loop
        stretch of a run): the step budget is ``integrator.max_steps`` per tick.
        """
        if not (t_end > self._t and math.isfinite(t_end)):
            raise ValueError(f't_end = {t_end!r} s: a step must end after t = {self._t!r} s')
        if not valid_command(brake_command):
            raise ValueError(f'brake command {brake_command!r} N: allowed is {ALLOWED_COMMAND}')
        ctl = self._ctl
        ctl[itg.C_T_END] = t_end
        command = min(float(brake_command), self._max_force)
        if self._fault_free:  # what BrakeFault.apply returns then; U_TAU is already tau
            ctl[itg.C_CMD] = command
        else:
            ctl[itg.C_CMD], self._U[dyn.U_TAU] = self._brake_fault.apply(
                self._t, command, self._U[dyn.U_F0], self._tau)
        ctl[itg.C_STOP] = 1.0 if stop_at_arrival else 0.0
        max_steps = self._max_steps
        ctl[itg.C_MAX_STEPS] = max_steps * ticks
        started = time.perf_counter()
        status = itg.tick(self._y, self._P, self._U, ctl, self._K, self._ext, self._dy)
        if status != itg.OK and status != itg.ARRIVED:
            budget = ''
            if status == itg.TOO_MANY_STEPS:  # the work of one tick is bounded: say by what
                what = 'the tick' if ticks == 1 else f'the {ticks} ticks of this call'
                budget = (f': integrator.max_steps = {max_steps} internal steps per tick, '
                          f'{time.perf_counter() - started:.3g} s of wall time, did not '
                          f'reach the end of {what}')
            raise IntegrationError(
                f'integration failed at t = {ctl[itg.C_T_END]:.6g} s '
                f'({itg.STATUS_TEXT[status]}{budget}); the state is kept at t = '
                f'{self._t:.6g} s. '
                f'Parameters: {self._params.physics()}')
        self._t = float(ctl[itg.C_T])
        return status == itg.ARRIVED

    # --- read-out ---------------------------------------------------------------------
    @property
    def params(self) -> Params:
        return self._params

    @property
    def span(self) -> float:
        """Horizontal distance between the supports, m (``cable.span``)."""
        return self._params['cable.span']

    @property
    def height_difference(self) -> float:
        """Drop from the upper to the lower support, m (``cable.height_difference``)."""
        return self._params['cable.height_difference']

    @property
    def t(self) -> float:
        """Simulated time since the last reset, s."""
        return self._t

    @property
    def y(self) -> np.ndarray:
        """The state vector (see ``dynamics``); a view: do not modify."""
        return self._y

    @property
    def packed(self) -> np.ndarray:
        """The packed parameter array the kernels read."""
        return self._P

    @property
    def tension(self) -> float:
        """Cable tension now, N."""
        return float(self._ctl[itg.C_TENSION])

    @property
    def brake_force(self) -> float:
        """Brake force the actuator applies now (after its lag), N."""
        return float(self._U[dyn.U_F0])

    @property
    def arrived(self) -> bool:
        """Whether the trolley has reached the lower support (a >= span) in this run."""
        return math.isfinite(self._ext[xt.X.t_arrival])

    def rates(self) -> dict[str, float]:
        """Time derivatives of the state now, by name (``du_dt`` = a'', ``dv_dt`` = f'', ...).

        ``power`` is the rate at which brake, friction, damping and drag take energy, W.
        """
        dy = np.empty(len(self._y))
        dyn.rhs(self._t, self._y, self._P, self._U, dy)
        out = {'da_dt': float(dy[dyn.Y_A]), 'df_dt': float(dy[dyn.Y_F]),
               'dtheta_dt': float(dy[dyn.Y_TH]), 'du_dt': float(dy[dyn.Y_U]),
               'dv_dt': float(dy[dyn.Y_V]), 'domega_dt': float(dy[dyn.Y_OM]),
               'power': float(dy[dyn.Y_WORK])}
        if self.lateral:
            out.update({'dy_dt': float(dy[dyn.Y_Y]), 'dphi_dt': float(dy[dyn.Y_PH]),
                        'duy_dt': float(dy[dyn.Y_UY]), 'domegaphi_dt': float(dy[dyn.Y_OPH])})
        return out

    def energy(self) -> float:
        """Mechanical energy now, J."""
        return float(dyn.energy(self._y, self._P))

    def dissipated_work(self) -> float:
        """Work done against brake, friction, damping and drag since the reset, J."""
        return float(self._y[dyn.Y_WORK])

    def energy_drift(self) -> tuple[float, float]:
        """Return ``(energy_drift_rel, E_scale)`` now, as :meth:`summary` defines them.

        Without the rest of the summary: /diagnostics reads it every simulated second.
        """
        scale = max(float(self._ext[xt.X.ke_max]), total_weight(self._params) * 1.0)
        return abs(self.energy() - self._e0 + self.dissipated_work()) / scale, scale

    def summary(self) -> dict:
        """Run summary: extremes over the whole simulated interval and the energy balance.

        ``energy_drift_rel`` is ``|E_end - E_0 + W| / E_scale`` with ``W`` the dissipated
        work and ``E_scale`` the largest kinetic energy of the run (at least the work of
        lifting the total weight by 1 m).
        """
        drift, scale = self.energy_drift()
        s = loads.summary(self._ext, self._params, self._P, self._y, self._t, drift, scale,
                          lambda: rest_point(self._params))
        s['initial_tension_n'] = self.initial_tension
        s['cable_length_m'] = float(self._P[dyn.P_LEN])  # unstretched, at the ride temperature
        s['dissipated_work_j'] = self.dissipated_work()
        s['sim_time_s'] = self._t
        return s

    # --- end-of-line read-outs (published by the node) ---------------------------
    def device_readings(self, i: int = 0) -> dict[str, DeviceReading]:
        """Each device's state now, by name (``devices.DEVICE_NAMES``), world frame."""
        y = self._y
        dev.device_readings(y[dyn.Y_A], y[dyn.Y_U], y[dyn.Y_V], self._P, self._readings)
        places = dev.device_positions(self._params)
        out = {}
        for i, name in enumerate(dev.DEVICE_NAMES):
            r = self._readings[i]
            enabled = bool(self._params[name + '.enabled'])
            out[name] = DeviceReading(
                enabled=enabled, engaged=bool(r[dev.R_ENGAGED] != 0.0),
                force_x=float(r[dev.R_FA]), force_z=-float(r[dev.R_FF]),
                stroke=float(r[dev.R_X]), stroke_available=places[name][1],
                energy=float(r[dev.R_V]), power=float(r[dev.R_PD]))
        return out

    def device_array(self, i: int = 0) -> np.ndarray:
        """Every device's reading now, one row each (``devices.DEVICE_NAMES``; ``R_*`` columns).

        The per-step read-out of the node: one call, no objects (:meth:`device_readings` is
        the same by name). The array is reused by the next call.
        """
        y = self._y
        dev.device_readings(y[dyn.Y_A], y[dyn.Y_U], y[dyn.Y_V], self._P, self._readings)
        return self._readings

    def readout(self, i: int = 0) -> np.ndarray:
        """Everything a step publishes, now, as one array (:mod:`slide_sim.core.readout`).

        One compiled call; the slots are ``readout.O_*``. The array is reused by the next
        call. Raises ValueError if the cable of weight cannot be solved at the state.
        """
        if not readout.read(self._t, self._y, self._dy, self._P, self._U,
                            self._ctl[itg.C_TENSION], self._warm, self._readings, self._out):
            raise ValueError(cable_readout.unsolved(self._y))
        return self._out

    def clearance_envelope(self) -> dict[str, list]:
        """Return the rider's clearance envelope so far (``loads.clearance_envelope``)."""
        return loads.clearance_envelope(self._ext, self.span)

    def wind(self) -> tuple[float, float, float]:
        """Return the wind the rider meets now, world frame (x, y, z up), m/s."""
        wa, wy, wf = wind_at(self._t, self._P, dyn.P_WIND_BLOCK)
        return float(wa), float(wy), float(-wf)

    def anchor_forces(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the cable's forces on the upper (A) and lower (B) support now, (x, y, z) N.

        The tension along each straight segment, or with a cable of weight the catenary
        segments' end forces (:func:`slide_sim.core.cable_readout.support_forces`).
        """
        if self.lateral:
            f = dyn.support_forces3(self._y, self._P)
            return np.array(f[:3]), np.array(f[3:])
        return cable_readout.support_forces(self._y, self._P)

    def cable_shape(self, n: int = 32) -> np.ndarray:
        """Return the cable now as a polyline A -> trolley -> B, float array (2n + 1, 3).

        World frame (x toward B, z up); straight segments, or the catenary with weight.
        """
        return cable_readout.shape_points(self._y, self._P, n)

    @property
    def cable_has_weight(self) -> bool:
        return self._params['cable.mass_per_length'] > 0.0

    def body_acceleration(self, i: int = 0) -> np.ndarray:
        """Acceleration of the rider's (body's) centre of mass now, world (x, y, z), m/s^2."""
        return np.array(dyn.rider_acceleration(self._y, self._dy, self._P))



def rest_point(params, tolerance: float = 1e-3) -> float | None:
    """Return where along the span a rider settles on the loaded line: its low point.

    The position of least energy of the line at rest: at each a the static state of the
    paper's (12)-(13b) (or the heavy cable's), the rider hanging straight down, and its total
    energy (potential and elastic, the devices' springs included: :meth:`Simulator.energy`),
    minimised over the span by golden-section search to ``tolerance`` m. On an elastic cable
    that is where the two cable segments pull at equal angles, not where the trolley's static
    sag is largest. None if the static state cannot be solved along the span.
    """
    from slide_sim.core.initial_conditions import InitialConditionError
    span = params['cable.span']

    def energy(a):
        return Simulator(params.replace({'initial.position': a, 'initial.angle': 0.0,
                                         'initial.lateral_angle': 0.0})).energy()

    ratio = (math.sqrt(5.0) - 1.0) / 2.0
    lo, hi = 1e-3 * span, (1.0 - 1e-3) * span
    try:
        x1, x2 = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
        e1, e2 = energy(x1), energy(x2)
        while hi - lo > tolerance:
            if e1 < e2:
                hi, x2, e2 = x2, x1, e1
                x1 = hi - ratio * (hi - lo)
                e1 = energy(x1)
            else:
                lo, x1, e1 = x1, x2, e2
                x2 = lo + ratio * (hi - lo)
                e2 = energy(x2)
    except (InitialConditionError, ValueError):
        return None
    return 0.5 * (lo + hi)
