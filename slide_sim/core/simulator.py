"""The stepping API of the physics core: a :class:`Simulator` advanced tick by tick.

The ROS node and the headless CLI both drive this class, so that a trajectory does not depend
on who steps it.  A brake command is held constant over each step (zero-order hold); the
actuator lag ``brake.time_constant`` acts on it inside the step, solved exactly.
"""

import math
from typing import Callable

import numpy as np

from slide_sim.core import dynamics as dyn
from slide_sim.core import integrator as itg
from slide_sim.core.initial_conditions import solve_initial
from slide_sim.core.params import SPECS, Params

KMH = 3.6
LIVE_PHYSICS = tuple(s.name for s in SPECS if s.live and s.group == 'physics')


class IntegrationError(RuntimeError):
    """A step could not be completed; the simulator keeps the last good state."""


class Simulator:
    """A trolley with a hanging body on an elastic cable, stepped under a brake command.

    >>> sim = Simulator(Params())
    >>> sim.step(0.01, brake_command=0.0)
    >>> round(sim.t, 2)
    0.01

    Parameters marked ``live`` in the declaration table take effect on :meth:`update`;
    the others (geometry, masses, initial state) on the next :meth:`reset`.
    """

    def __init__(self, params: Params):
        self._next = params
        self._K = itg.work_array()
        self._dy = np.empty(dyn.N_Y)
        self.reset()

    # --- set-up -----------------------------------------------------------------------
    def reset(self, params: Params | None = None) -> None:
        """Re-solve the initial state (equations 12, 13b) and restart time at 0."""
        params = params if params is not None else self._next
        f0, t0 = solve_initial(params)  # raises before anything changes
        self._params = self._next = params
        self._P = dyn.pack(params)
        self._y = np.zeros(dyn.N_Y)
        self._y[dyn.Y_A] = params['initial.position']
        self._y[dyn.Y_F] = f0
        self._y[dyn.Y_TH] = params['initial.angle']
        self._U = np.array([0.0, 0.0, params['brake.time_constant'], 0.0])
        self._t = 0.0
        self.initial_tension = t0
        self._ctl = np.zeros(itg.N_C)
        self._ctl[itg.C_RTOL] = params['integrator.rtol']
        self._ctl[itg.C_ATOL] = params['integrator.atol']
        self._ctl[itg.C_MAX_STEPS] = params['integrator.max_steps']
        self._ext = itg.new_extremes()
        tension = dyn.rhs(0.0, self._y, self._P, self._U, self._dy)
        self._ctl[itg.C_TENSION] = tension
        itg.update_extremes(self._ext, self._y, self._dy, tension, self._P)
        self._e0 = float(dyn.energy(self._y, self._P))

    def update(self, params: Params) -> None:
        """Apply the live parameters of ``params`` now; keep the rest for the next reset."""
        self._next = params
        self._params = self._params.replace({n: params[n] for n in LIVE_PHYSICS})
        self._P[:] = dyn.pack(self._params)
        self._U[dyn.U_TAU] = self._params['brake.time_constant']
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
        if not (math.isfinite(brake_command) and brake_command >= 0.0):
            raise ValueError(f'brake command {brake_command!r} N: allowed is a finite force '
                             '>= 0 N (larger than brake.max_force is clamped)')
        ctl = self._ctl
        ctl[itg.C_T_END] = self._t + dt
        ctl[itg.C_CMD] = min(float(brake_command), self._params['brake.max_force'])
        ctl[itg.C_STOP] = 1.0 if stop_at_arrival else 0.0
        status = itg.tick(self._y, self._P, self._U, ctl, self._K, self._ext, self._dy)
        if status != itg.OK and status != itg.ARRIVED:
            raise IntegrationError(
                f'integration failed at t = {ctl[itg.C_T_END]:.6g} s '
                f'({itg.STATUS_TEXT[status]}); the state is kept at t = {self._t:.6g} s. '
                f'Parameters: {self._params.physics()}')
        self._t = float(ctl[itg.C_T])
        return status == itg.ARRIVED

    # --- read-out ---------------------------------------------------------------------
    @property
    def params(self) -> Params:
        return self._params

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
    def acceleration(self) -> np.ndarray:
        """``dy/dt`` at the current state, after the last step."""
        return self._dy

    @property
    def arrived(self) -> bool:
        """Whether the trolley has reached the lower support (a >= span) in this run."""
        return math.isfinite(self._ext[itg.X_T_ARR])

    def energy(self) -> float:
        """Mechanical energy now, J."""
        return float(dyn.energy(self._y, self._P))

    def dissipated_work(self) -> float:
        """Work done against brake, friction, damping and drag since the reset, J."""
        return float(self._y[dyn.Y_WORK])

    def summary(self) -> dict:
        """Run summary: extremes over the whole simulated interval and the energy balance.

        ``energy_drift_rel`` is ``|E_end - E_0 + W| / E_scale`` with ``W`` the dissipated
        work and ``E_scale`` the largest kinetic energy of the run (at least the work of
        lifting the total weight by 1 m).
        """
        x = self._ext
        p = self._params
        weight = (p['body.mass'] + p['trolley.mass']) * p['gravity']
        scale = max(float(x[itg.X_KE]), weight * 1.0)
        drift = abs(self.energy() - self._e0 + self.dissipated_work()) / scale
        arrival = float(x[itg.X_T_ARR])
        return {
            'arrival_time_s': arrival if math.isfinite(arrival) else None,
            'arrival_speed_kmh': float(x[itg.X_V_ARR]) * KMH if math.isfinite(arrival) else None,
            'max_speed_kmh': float(x[itg.X_SPEED]) * KMH,
            'max_body_speed_kmh': float(x[itg.X_BODY_SPEED]) * KMH,
            'max_tension_n': float(x[itg.X_TENSION]),
            'initial_tension_n': self.initial_tension,
            'cable_length_m': float(self._P[dyn.P_LEN]),  # unstretched, at the ride temperature
            'max_sag_m': float(x[itg.X_F]),
            'max_sag_below_chord_m': float(x[itg.X_SAG]),
            'theta_min_rad': float(x[itg.X_TH_MIN]),
            'theta_max_rad': float(x[itg.X_TH_MAX]),
            'max_decel_g': max(0.0, float(x[itg.X_DECEL])),
            'energy_drift_rel': drift,
            'energy_scale_j': scale,
            'dissipated_work_j': self.dissipated_work(),
            'sim_time_s': self._t,
            'integrator_steps': int(x[itg.X_ACC_STEPS]),
            'rejected_steps': int(x[itg.X_REJ_STEPS]),
        }


BrakeLaw = Callable[[float, Simulator], float]


def run(params: Params, duration: float, rate: float, stop_on_arrival: bool = False,
        brake: BrakeLaw | None = None, on_sample: Callable[[Simulator], None] | None = None
        ) -> Simulator:
    """Run headless for ``duration`` s at ``rate`` ticks per second; return the simulator.

    ``brake(t, sim)`` gives the command for the next tick (default 0 N); ``on_sample(sim)``
    sees the state after every tick and once at the start.
    """
    sim = Simulator(params)
    dt = 1.0 / rate
    n_ticks = int(round(duration * rate))
    if on_sample is not None:
        on_sample(sim)
    for k in range(n_ticks):
        command = brake(sim.t, sim) if brake is not None else 0.0
        # Tick boundaries are k*dt exactly, so no rounding accumulates over a long run.
        stopped = sim.step((k + 1) * dt - sim.t, command, stop_on_arrival)
        if on_sample is not None:
            on_sample(sim)
        if stopped:
            break
    return sim
