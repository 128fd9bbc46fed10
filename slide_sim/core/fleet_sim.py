"""Several riders on one line: the :class:`FleetSimulator` behind ``Simulator`` for N > 1.

``Simulator(params)`` with ``dispatch.count`` > 1 builds one of these (core/simulator.py):
the same stepping and read-out API, with per-rider read-outs (``readout(i)``, ``riders``)
and one brake command per trolley.  The kernel is :mod:`slide_sim.core.fleet`; this module
holds what happens between its calls (docs/model.md, "Several riders on one line"):

* **dispatch**: rider i leaves the platform at its release time (``params.release_times``);
  until then it waits off the rope.  It is clipped on where the rope passes
  ``initial.position`` and hangs there at rest, at the height where the rope carries it
  (its static equilibrium with the others held where they are);
* **unloading**: the staff unclip a rider ``dispatch.unload_time_s`` after it first reached
  the landing zone (``landing.start``), if it is at the landing end then (from
  ``landing.start`` on; else as soon as it is back there), and it leaves the line; a rider
  stranded short of the landing zone stays; a line without a landing zone unloads no one;
* **the end of the line catches one trolley at a time**: the line-mounted devices (arrest,
  arrestor, EAD, end stop: a brake block on the line, a bumper) act on the foremost trolley
  only; the one behind meets the rider in front, not the brake, until that rider is unloaded
  and the block is back at its reset position.  A magnetic stretch brakes every trolley.

Each of these changes what is on the line; the energy it adds or takes (a rider clipped on,
one taken off, a device handed to the next trolley) is booked in ``booked_energy_j`` so
that ``E + W - E0 - booked`` measures the integration alone.
"""

import math

import numpy as np

from slide_sim.core import devices as dev
from slide_sim.core import dynamics as dyn
from slide_sim.core import extremes as xt
from slide_sim.core import fleet as fl
from slide_sim.core import integrator as itg
from slide_sim.core import loads, readout
from slide_sim.core.brake_input import ALLOWED as ALLOWED_COMMAND
from slide_sim.core.brake_input import valid_command
from slide_sim.core.device_table import DEVICES
from slide_sim.core.initial_conditions import solve_initial
from slide_sim.core.integration_error import IntegrationError
from slide_sim.core.params import (
    LIVE_PHYSICS,
    Params,
    release_times,
    rider_params,
    total_weight,
)
from slide_sim.core.state import State

# Line-mounted devices (one trolley at a time) by kind; a magnetic stretch brakes each.
_ONE_AT_A_TIME = tuple(i for i, d in enumerate(DEVICES) if d.kind != 'eddy_stretch')


class _RiderView:
    """What :class:`State` reads of a simulator, for one rider of the fleet."""

    __slots__ = ('_fleet', '_i', '_y', '_P')

    def __init__(self, fleet, i):
        self._fleet = fleet
        self._i = i
        self._y = fleet._Y[i * dyn.N_Y:(i + 1) * dyn.N_Y]
        self._P = fleet._PP[i]

    @property
    def t(self):
        return self._fleet.t

    @property
    def tension(self):
        return float(self._fleet._LN[fl.L_TEN + self._i])

    @property
    def brake_force(self):
        return float(self._fleet._UU[self._i, dyn.U_F0])


class FleetSimulator:
    """N riders on one line, stepped under one brake command per trolley; see the module."""

    def __init__(self, params: Params, rest_point=None):
        # rest_point(params): where a rider settles on the loaded line (simulator.rest_point),
        # for a stranded rider's low point; given by Simulator, which builds this class.
        self._rest_point = rest_point
        self._next = params
        self.reset()

    # --- set-up -----------------------------------------------------------------------
    def reset(self, params: Params | None = None) -> None:
        """Start again at t = 0: rider 0 on the line, the others waiting."""
        params = params if params is not None else self._next
        if params['dispatch.count'] < 2:
            raise ValueError('a FleetSimulator carries dispatch.count >= 2 riders')
        riders = rider_params(params)
        f0, t0 = solve_initial(riders[0])  # raises before anything changes
        self._params = self._next = params
        self._riders = riders
        n = len(riders)
        self.rider_count = n
        self.lateral = False
        self._release = release_times(params)
        self._PP = np.ascontiguousarray(np.stack([dyn.pack(p) for p in riders]))
        self._dev_on = self._PP[:, dev.DEV_ON].copy()
        self._UU = np.zeros((n, dyn.N_U))
        self._UU[:, dyn.U_TAU] = params['brake.time_constant']
        self._LN = fl.new_line(n, params['dispatch.bumper_stiffness'],
                               params['dispatch.bumper_damping'],
                               params['dispatch.bumper_distance'])
        self._Y = np.zeros(n * dyn.N_Y)
        self._dY = np.zeros(n * dyn.N_Y)
        self._EXT = np.ascontiguousarray(np.stack([xt.new_extremes() for _ in riders]))
        self._LX = fl.new_line_figures()
        self._STARTS = np.zeros((n, dev.N_DEV))
        self._K = itg.work_array(n * dyn.N_Y)
        self._ctl = np.zeros(itg.N_C)
        self._ctl[itg.C_RTOL] = params['integrator.rtol']
        self._ctl[itg.C_ATOL] = params['integrator.atol']
        self._max_steps = params['integrator.max_steps']
        self._max_force = params['brake.max_force']
        self._t = 0.0
        self._booked = 0.0
        self._released = [False] * n
        self._off = [False] * n
        self._off_time: list[float | None] = [None] * n
        self._release_time: list[float | None] = [None] * n
        self.initial_tension = t0
        self._out = np.zeros(readout.N_OUT)
        self._readings = np.zeros((dev.N_DEV, dev.N_R))
        self._warm = np.zeros(dyn.cat.N_WARM)
        self._views = tuple(State(_RiderView(self, i)) for i in range(n))
        self.state = self._views[0]
        # Rider 0 leaves at t = 0 from today's static start; the line's samples begin there.
        y0 = self._Y[:dyn.N_Y]
        y0[dyn.Y_A] = riders[0]['initial.position']
        y0[dyn.Y_F] = f0
        y0[dyn.Y_TH] = riders[0]['initial.angle']
        self._LN[fl.L_ST] = fl.ON
        self._released[0] = True
        self._release_time[0] = 0.0
        self._hand_over()
        self._e0 = self.energy()
        self._LX[fl.X_SAMPLE_K] = self._first_sample_after(0.0)
        self._start_rider(0)
        self._release_due()

    def _first_sample_after(self, t):
        dt = fl.SAMPLE_DT
        k = math.floor(t / dt)
        while k * dt > t:
            k -= 1
        while k * dt <= t:
            k += 1
        return float(k)

    def _start_rider(self, i):
        tension = fl.rhs(self._t, self._Y, self._PP, self._UU, self._LN, self._dY)
        self._ctl[itg.C_TENSION] = tension
        o = i * dyn.N_Y
        xt.start(self._EXT[i], self._t, self._Y[o:o + dyn.N_Y], self._dY[o:o + dyn.N_Y],
                 tension, self._PP[i], self._STARTS[i])

    def _hand_over(self):
        """Give the line's devices to the foremost trolley on the line; the others' are off."""
        on = [i for i in range(self.rider_count) if self._LN[fl.L_ST + i] == fl.ON]
        front = max(on, key=lambda i: self._Y[i * dyn.N_Y + dyn.Y_A], default=None)
        for i in range(self.rider_count):
            for d in _ONE_AT_A_TIME:
                self._PP[i, dev.DEV_ON[d]] = self._dev_on[i, d] if i == front else 0.0
            dev.device_starts(self._PP[i], self._STARTS[i])

    def _changed(self, change):
        """Apply a change of what is on the line, booking the energy it adds or takes."""
        before = self.energy()
        change()
        self._hand_over()
        after = self.energy()
        self._booked += after - before

    def _release_due(self):
        """Clip on every rider whose release time has come."""
        for i in range(self.rider_count):
            if not self._released[i] and self._release[i] <= self._t:
                self._changed(lambda i=i: self._clip_on(i))
                self._start_rider(i)

    def _clip_on(self, i):
        """Rider i on the rope at initial.position, at rest where the rope carries it."""
        from scipy.optimize import brentq
        p = self._riders[i]
        o = i * dyn.N_Y
        y = self._Y[o:o + dyn.N_Y]
        y[:] = 0.0
        y[dyn.Y_A] = p['initial.position']
        y[dyn.Y_TH] = p['initial.angle']
        self._LN[fl.L_ST + i] = fl.ON
        self._released[i] = True
        self._release_time[i] = self._t
        self._hand_over()

        def fall(f):
            y[dyn.Y_F] = f
            fl.rhs(self._t, self._Y, self._PP, self._UU, self._LN, self._dY)
            return self._dY[o + dyn.Y_V]

        # From above the rope (no stretch: it falls) down until the rope holds it.
        span, h = p['cable.span'], p['cable.height_difference']
        lo = p['initial.position'] * h / span - 1.0
        step = 1.0
        hi = lo + step
        while fall(hi) > 0.0:
            lo = hi
            step *= 2.0
            hi = lo + step
            if step > 1e4:
                raise ValueError(f'rider {i}: the rope does not carry it at '
                                 f"initial.position = {p['initial.position']} m")
        y[dyn.Y_F] = brentq(fall, lo, hi, xtol=1e-12, rtol=1e-15, maxiter=200)

    def _unload_due(self):
        """Take off every rider due at the platform (see the module: unloading)."""
        for i in range(self.rider_count):
            due = self._unload_time(i)
            if (due is not None and self._t >= due - 1e-9
                    and self._Y[i * dyn.N_Y + dyn.Y_A] >= self._params['landing.start']):
                self._changed(lambda i=i: self._take_off(i))

    def _unload_time(self, i):
        """When rider i is due to be unclipped (None: not on the line, or not yet arrived)."""
        if self._LN[fl.L_ST + i] != fl.ON:
            return None
        entry = self._LX[fl.X_ZONE + i]
        if not math.isfinite(entry):
            return None
        return float(entry) + self._params['dispatch.unload_time_s']

    def place(self, i: int, a: float, f: float, u: float = 0.0, v: float = 0.0) -> None:
        """Put rider i (on the line) at (a, f) with the trolley's velocity (u, v), swing at rest.

        A set-up for tests and scenarios (two trolleys head-on); the energy it adds is
        booked (:attr:`booked_energy`), so the balance still measures the integration.
        """
        if self._LN[fl.L_ST + i] != fl.ON:
            raise ValueError(f'rider {i} is not on the line')

        def move():
            y = self._rider_y(i)
            y[dyn.Y_A], y[dyn.Y_F], y[dyn.Y_U], y[dyn.Y_V] = a, f, u, v
            y[dyn.Y_TH] = y[dyn.Y_OM] = 0.0

        self._changed(move)
        self._start_rider(i)

    def _take_off(self, i):
        self._LN[fl.L_ST + i] = fl.OFF
        self._off[i] = True
        self._off_time[i] = self._t

    def _next_event(self, t_end):
        """Return the next instant in (t, t_end] at which the line may change (a release...)."""
        p = self._params
        ends = [t_end]
        ends += [r for i, r in enumerate(self._release) if not self._released[i] and
                 r > self._t]
        if p['landing.end'] > p['landing.start']:
            for i in range(self.rider_count):
                if self._LN[fl.L_ST + i] != fl.ON:
                    continue
                due = self._unload_time(i)
                if due is None:
                    # An arrival inside a call is known only at its end: calls no longer
                    # than the wait, so that no unload instant is passed unseen.
                    ends.append(self._t + max(p['dispatch.unload_time_s'], 0.5))
                elif due > self._t:
                    ends.append(due)
                else:  # due, but rolled back out of the landing zone: look again soon
                    ends.append(self._t + 0.5)
        # An instant within rounding of the call's end (or of now) is the end: no sliver of a
        # step is left to integrate (it would be below the integrator's smallest step).
        eps = 1e-9 * max(1.0, abs(t_end))
        later = [e for e in ends if e > self._t + eps]
        t_to = min(later) if later else t_end
        return t_end if t_end - t_to < eps else t_to

    # --- stepping ---------------------------------------------------------------------
    def update(self, params: Params) -> None:
        """Apply the live parameters of ``params`` to every rider now."""
        self._next = params
        live = {n: params[n] for n in LIVE_PHYSICS}
        self._params = self._params.replace(live)
        self._riders = [r.replace(live) for r in self._riders]
        for i, r in enumerate(self._riders):
            fresh = dyn.pack(r)
            self._dev_on[i] = fresh[dev.DEV_ON]
            keep = self._PP[i, dyn.P_WARM:dyn.P_WARM + dyn.cat.N_WARM].copy()
            self._PP[i] = fresh
            self._PP[i, dyn.P_WARM:dyn.P_WARM + dyn.cat.N_WARM] = keep
        self._UU[:, dyn.U_TAU] = self._params['brake.time_constant']
        self._max_force = self._params['brake.max_force']
        self._hand_over()
        self._ctl[itg.C_TENSION] = fl.rhs(self._t, self._Y, self._PP, self._UU, self._LN,
                                          self._dY)

    def _commands(self, brake_command):
        n = self.rider_count
        if np.ndim(brake_command) == 0:
            values = [brake_command] * n
        else:
            values = list(brake_command)
            if len(values) != n:
                raise ValueError(f'{len(values)} brake commands for {n} trolleys: one per '
                                 'trolley, or one float for all')
        for v in values:
            if not valid_command(v):
                raise ValueError(f'brake command {v!r} N: allowed is {ALLOWED_COMMAND}')
        return np.array([min(float(v), self._max_force) for v in values])

    def step(self, dt: float, brake_command=0.0, stop_at_arrival: bool = False) -> bool:
        """Advance by ``dt`` seconds; see :meth:`step_to`."""
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ValueError(f'dt = {dt!r} s: a step must be a finite time > 0')
        return self.step_to(self._t + dt, brake_command, stop_at_arrival)

    def step_to(self, t_end: float, brake_command=0.0, stop_at_arrival: bool = False,
                ticks: int = 1) -> bool:
        """Advance to ``t_end`` with ``brake_command`` (one float, or one per trolley) held.

        Riders are released and unloaded at their instants inside the interval.  Never
        stops at an arrival (several riders arrive at several instants): returns False.
        """
        if not (t_end > self._t and math.isfinite(t_end)):
            raise ValueError(f't_end = {t_end!r} s: a step must end after t = {self._t!r} s')
        commands = self._commands(brake_command)
        ctl = self._ctl
        ctl[itg.C_MAX_STEPS] = self._max_steps * ticks
        while self._t < t_end:
            t_to = self._next_event(t_end)
            ctl[itg.C_T] = self._t
            ctl[itg.C_T_END] = t_to
            status = fl.tick(self._Y, self._PP, self._UU, self._LN, ctl, self._K, self._EXT,
                             self._LX, self._STARTS, self._dY, commands)
            if status != itg.OK:
                raise IntegrationError(
                    f'integration failed at t = {ctl[itg.C_T_END]:.6g} s '
                    f'({itg.STATUS_TEXT[status]}); the state is kept at t = {self._t:.6g} s. '
                    f'Parameters: {self._params.physics()}')
            self._t = float(ctl[itg.C_T])
            self._unload_due()
            self._release_due()
        return False

    # --- read-out ---------------------------------------------------------------------
    @property
    def params(self) -> Params:
        return self._params

    @property
    def riders(self) -> tuple:
        """Each rider's state, a read-only :class:`State` view (as ``sim.state``)."""
        return self._views

    def released(self, i: int) -> bool:
        """Whether rider i has left the platform (it may have left the line since)."""
        return self._released[i]

    def on_line(self, i: int) -> bool:
        """Whether rider i is on the line now (released, not yet unclipped at the landing)."""
        return self._LN[fl.L_ST + i] == fl.ON

    @property
    def span(self) -> float:
        return self._params['cable.span']

    @property
    def height_difference(self) -> float:
        return self._params['cable.height_difference']

    @property
    def t(self) -> float:
        return self._t

    @property
    def y(self) -> np.ndarray:
        """Rider 0's state vector (a view)."""
        return self._Y[:dyn.N_Y]

    @property
    def packed(self) -> np.ndarray:
        return self._PP[0]

    @property
    def tension(self) -> float:
        """The cable's largest tension now, N."""
        return float(self._ctl[itg.C_TENSION])

    @property
    def brake_force(self) -> float:
        """Rider 0's brake force now, N (:attr:`brake_forces`: every trolley's)."""
        return float(self._UU[0, dyn.U_F0])

    @property
    def brake_forces(self) -> tuple:
        return tuple(float(f) for f in self._UU[:, dyn.U_F0])

    @property
    def arrived(self) -> bool:
        """Whether every rider has reached the lower support."""
        return all(math.isfinite(e[xt.X.t_arrival]) for e in self._EXT)

    @property
    def cable_has_weight(self) -> bool:
        return self._params['cable.mass_per_length'] > 0.0

    def energy(self) -> float:
        """Return the mechanical energy now (riders on the line, cable, bumpers), J."""
        return float(fl.energy(self._Y, self._PP, self._LN))

    def dissipated_work(self) -> float:
        """Work done against brakes, friction, drag, devices and bumpers since the reset, J."""
        return float(self._Y[dyn.Y_WORK::dyn.N_Y].sum())

    @property
    def booked_energy(self) -> float:
        """Energy added by what changed on the line (riders clipped on, taken off), J."""
        return self._booked

    def energy_drift(self) -> tuple[float, float]:
        """Return ``(|E - E0 - booked + W| / E_scale, E_scale)``, E_scale over every rider."""
        scale = max(max(float(e[xt.X.ke_max]) for e in self._EXT),
                    max(total_weight(p) for p in self._riders) * 1.0)
        drift = abs(self.energy() - self._e0 - self._booked + self.dissipated_work())
        return drift / scale, scale

    def _rider_y(self, i):
        return self._Y[i * dyn.N_Y:(i + 1) * dyn.N_Y]

    def rider_summary(self, i: int) -> dict:
        """Rider i's summary: the keys of a one-rider summary, its own figures."""
        drift, scale = self.energy_drift()
        p = self._riders[i]
        rest = self._rest_point
        s = loads.summary(self._EXT[i], p, self._PP[i], self._rider_y(i), self._t, drift,
                          scale, None if rest is None else (lambda: rest(p)))
        s['initial_tension_n'] = self.initial_tension
        s['cable_length_m'] = float(self._PP[i, dyn.P_LEN])
        s['dissipated_work_j'] = float(self._rider_y(i)[dyn.Y_WORK])
        s['sim_time_s'] = self._t
        s['rider'] = i
        s['release_time_s'] = self._release[i]
        s['released'] = self._released[i]
        s['unloaded_time_s'] = self._off_time[i]
        return s

    def summary(self) -> dict:
        """Return the line's summary: ``riders`` (one summary each) and the line's figures."""
        from slide_sim.core import fleet_figures
        return fleet_figures.summary(self)

    # --- per-rider read-outs (the node's) ------------------------------------------------
    def readout(self, i: int = 0) -> np.ndarray:
        """Everything a step publishes for rider i (:mod:`readout`'s slots).

        ``O_TENSION`` is the tension at rider i's trolley, ``O_UPPER``/``O_LOWER`` the
        supports' forces with every load on the rope. The array is reused by the next call.
        """
        o = i * dyn.N_Y
        P = self._PP[i].copy()
        P[dyn.P_MU] = 0.0   # the supports come from the line below: no one-load solve
        readout.read(self._t, self._Y[o:o + dyn.N_Y], self._dY[o:o + dyn.N_Y], P,
                     self._UU[i], self._LN[fl.L_TEN + i], self._warm, self._readings,
                     self._out)
        ax, az, bx, bz = self._line_supports()
        self._out[readout.O_UPPER:readout.O_UPPER + 3] = (ax, 0.0, az)
        self._out[readout.O_LOWER:readout.O_LOWER + 3] = (bx, 0.0, bz)
        return self._out

    def _line_supports(self):
        ln = self._LN.copy()
        fl.rhs(self._t, self._Y, self._PP, self._UU, ln, np.empty_like(self._dY))
        return ln[fl.L_AX], ln[fl.L_AZ], ln[fl.L_BX], ln[fl.L_BZ]

    def anchor_forces(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the cable's forces on the upper and lower support, every load on, (x, y, z)."""
        ax, az, bx, bz = self._line_supports()
        return np.array([ax, 0.0, az]), np.array([bx, 0.0, bz])

    def device_array(self, i: int = 0) -> np.ndarray:
        """Rider i's devices' readings now (``devices.DEVICE_NAMES`` rows, ``R_*`` columns)."""
        y = self._rider_y(i)
        dev.device_readings(y[dyn.Y_A], y[dyn.Y_U], y[dyn.Y_V], self._PP[i], self._readings)
        return self._readings

    def device_readings(self, i: int = 0) -> dict:
        """Rider i's devices' state now, by name (as ``Simulator.device_readings``)."""
        from slide_sim.core.loads import DeviceReading
        r_all = self.device_array(i)
        places = dev.device_positions(self._riders[i])
        out = {}
        for k, name in enumerate(dev.DEVICE_NAMES):
            r = r_all[k]
            out[name] = DeviceReading(
                enabled=bool(self._PP[i, dev.DEV_ON[k]] != 0.0),
                engaged=bool(r[dev.R_ENGAGED] != 0.0), force_x=float(r[dev.R_FA]),
                force_z=-float(r[dev.R_FF]), stroke=float(r[dev.R_X]),
                stroke_available=places[name][1], energy=float(r[dev.R_V]),
                power=float(r[dev.R_PD]))
        return out

    def body_acceleration(self, i: int = 0) -> np.ndarray:
        """Rider i's body acceleration now, world (x, y, z), m/s^2."""
        o = i * dyn.N_Y
        return np.array(dyn.rider_acceleration(self._Y[o:o + dyn.N_Y],
                                               self._dY[o:o + dyn.N_Y], self._PP[i]))

    def wind(self, i: int = 0) -> tuple[float, float, float]:
        from slide_sim.core.wind import wind_at
        wa, wy, wf = wind_at(self._t, self._PP[i], dyn.P_WIND_BLOCK)
        return float(wa), float(wy), float(-wf)

    def clearance_envelope(self, i: int = 0) -> dict:
        return loads.clearance_envelope(self._EXT[i], self.span)

    def cable_shape(self, n: int = 32) -> np.ndarray:
        """Return the cable now as a polyline A -> each load on it -> B, (k, 3), world frame."""
        from slide_sim.core import fleet_figures
        return fleet_figures.cable_shape(self, n)
