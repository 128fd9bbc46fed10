"""The ROS simulation standard (``simulation_interfaces``) served by ``zipline_sim``.

Thin wiring: every answer is made of what the node already does (pause, reset, one step, the
state it published), so the standard and the node's own ``~/pause``, ``~/reset`` and
``~/step`` share one definition of each behaviour. Under the node's name, as Gazebo serves
them under its server's: ``~/get_simulator_features``, ``~/get_simulation_state``, ... (the
table is in docs/ros.md, "The simulation standard").

Stepping. ``~/step_simulation`` (a service) and ``~/simulate_steps`` (an action) take N steps
while paused and answer when they are done. The steps are taken by the node's run loop, not
in a callback: in lockstep each one waits for the controller's answer to the state before it,
as when the run plays (docs/ros.md, "Lockstep protocol"), which a callback could not do (the
executor cannot be spun from inside one of its callbacks). So the action's goal is a
coroutine that awaits each step, and the service is served by a small node of its own in a
thread of its own (rclpy's EventsExecutor cannot run a service whose callback awaits), whose
callback hands the request to the run loop and waits for it. Both go through
:class:`StepRequests`.

Entities: ``trolley`` and ``rider``, their ground truth in the node's frame (``frame_id``):
the state last published (the same numbers as the state topics), the rider's acceleration as
``rider/acceleration`` gives it; the accelerations it does not hold are NaN (``NOT_READ``).
"""

import atexit
import collections
import math
import re
import threading
from typing import NamedTuple

import rclpy
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.executors import ExternalShutdownException, ShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.task import Future
from simulation_interfaces.action import SimulateSteps
from simulation_interfaces.msg import EntityCategory, Result, SimulationState, SimulatorFeatures
from simulation_interfaces.srv import (
    DeleteEntity,
    GetEntities,
    GetEntitiesStates,
    GetEntityBounds,
    GetEntityInfo,
    GetEntityState,
    GetSimulationState,
    GetSimulatorFeatures,
    ResetSimulation,
    SetEntityState,
    SetSimulationState,
    SpawnEntity,
    StepSimulation,
)

from slide_sim import __version__
from slide_sim.core.initial_conditions import InitialConditionError, solve_initial
from slide_sim.core.params import ParameterError
from slide_sim.core.run import FAILED as RUN_FAILED
from slide_sim.recording.emitter import rider_count
from slide_sim.ros.serve import serve

OK = Result.RESULT_OK
UNSUPPORTED = Result.RESULT_FEATURE_UNSUPPORTED
NOT_FOUND = Result.RESULT_NOT_FOUND
FAILED = Result.RESULT_OPERATION_FAILED

# What slide_sim supports, as GetSimulatorFeatures says it (SimulatorFeatures.msg): no
# spawning, deleting, named poses, bounds, tags, spawnables or worlds. ResetSimulation resets
# time and state together (SCOPE_DEFAULT, SCOPE_ALL, or TIME | STATE), so neither scope flag
# alone is claimed.
FEATURES = (
    SimulatorFeatures.ENTITY_CATEGORIES,
    SimulatorFeatures.ENTITY_STATE_GETTING,
    SimulatorFeatures.ENTITY_STATE_SETTING,
    SimulatorFeatures.ENTITY_INFO_GETTING,
    SimulatorFeatures.SIMULATION_RESET,
    SimulatorFeatures.SIMULATION_STATE_GETTING,
    SimulatorFeatures.SIMULATION_STATE_SETTING,
    SimulatorFeatures.SIMULATION_STATE_PAUSE,
    SimulatorFeatures.STEP_SIMULATION_SINGLE,
    SimulatorFeatures.STEP_SIMULATION_MULTIPLE,
    SimulatorFeatures.STEP_SIMULATION_ACTION,
)

TROLLEY, RIDER = 'trolley', 'rider'


class Entity(NamedTuple):
    """One of the standard's entities: a trolley or a rider, of rider ``index`` on the line."""

    category: int
    description: str
    kind: str   # TROLLEY or RIDER
    index: int  # the rider on the line (dispatch), 0 for one rider


def entities(riders: int) -> dict[str, Entity]:
    """Return the entities of a line with ``riders`` riders, by name.

    One rider: ``trolley`` and ``rider``. Several (``dispatch.count``): ``trolley_<i>`` and
    ``rider_<i>``, the names of their /tf frames.
    """
    out = {}
    for i in range(riders):
        tail = '' if riders == 1 else f'_{i}'
        whose = '' if riders == 1 else f' of rider {i} of {riders}'
        out[TROLLEY + tail] = Entity(
            EntityCategory.CATEGORY_DYNAMIC_OBJECT,
            f'the trolley{whose}: the point where the body hangs from the cable'
            + ('; SetEntityState places it on the line (position and speed along the cable)'
               if riders == 1 else ''), TROLLEY, i)
        out[RIDER + tail] = Entity(
            EntityCategory.CATEGORY_HUMAN,
            f'the rider{whose} (the hanging body): its centre of mass, hanging from the '
            'trolley', RIDER, i)
    return out

# SetEntityState: how far (m) a requested trolley position may lie from the loaded cable, and
# how much of a requested velocity (m/s, plus this fraction of the speed) may point off it.
ON_CABLE = 0.05
ALONG_CABLE = 0.01
ALONG_CABLE_RATIO = 0.01
TANGENT_STEP = 1e-3  # m: the finite difference for the slope of the trolley's static path
# The accelerations the published state does not hold (the trolley's, the rider's angular):
# NaN, "not known". The model's rates at the state (Simulator.rates) would give them, but
# evaluating them moves the heavy cable's warm start and so the next tick (by ~1e-15 m):
# a query must not change the run.
NOT_READ = math.nan


def _result(msg, code: int, text: str = ''):
    msg.result, msg.error_message = code, text
    return msg


class StepRequest:
    """N steps asked for while paused; the run loop takes them (:meth:`StepRequests.take`).

    ``on_step(done)`` is called after each step (in the run loop's thread), ``finish(code,
    text)`` once at the end; ``cancelled`` ends it before the next step.
    """

    def __init__(self, steps: int, on_step, finish):
        self.steps = steps
        self.done = 0
        self.cancelled = False
        self.on_step = on_step
        self.finish = finish


class StepRequests:
    """The step requests waiting for the run loop, first come first served (thread safe)."""

    def __init__(self):
        self._queue = collections.deque()
        self._lock = threading.Lock()

    def add(self, request: StepRequest) -> None:
        with self._lock:
            self._queue.append(request)

    @property
    def pending(self) -> bool:
        """Tell whether a request waits that is not cancelled (cancelled ones are finished)."""
        return bool(self._queue) and self.current() is not None

    def current(self) -> StepRequest | None:
        """Return the request to step now (cancelled ones are finished and dropped)."""
        with self._lock:
            while self._queue and self._queue[0].cancelled:
                request = self._queue.popleft()
                request.finish(OK, f'cancelled after {request.done} of {request.steps} steps')
            return self._queue[0] if self._queue else None

    def stepped(self) -> None:
        """Count one step of the current request; finish it when all are done."""
        request = self._queue[0]
        request.done += 1
        request.on_step(request.done)
        if request.done >= request.steps:
            with self._lock:
                self._queue.popleft()
            request.finish(OK, '')

    def abort(self, code: int, text: str) -> None:
        """Finish every waiting request with ``code`` (the run failed, ended or was reset)."""
        with self._lock:
            waiting, self._queue = list(self._queue), collections.deque()
        for request in waiting:
            request.finish(code, f'{text} after {request.done} of {request.steps} steps')


class SimStandard:
    """The standard's services and action on a :class:`ZiplineSim` node (module docstring).

    ``ready(executor)`` is the node's schedule (in lockstep: the wait for the controller's
    answer; False when it must not step), ``guard(advance)`` takes the node's one step
    ``advance()`` as its loop does (:meth:`ContextWatch.step`). Create it last in the node's
    constructor: the step service starts a thread.
    """

    def __init__(self, node, ready, guard, advance):
        self._node = node
        self._entities = entities(rider_count(node.simulation.sim))
        self._ready = ready
        self._step = lambda: guard(advance)
        self.requests = StepRequests()
        self.stopped = False  # a stop paused the run at its start (until played)
        srv = node.create_service
        srv(GetSimulatorFeatures, '~/get_simulator_features', self.features_callback)
        srv(GetSimulationState, '~/get_simulation_state', self.get_state_callback)
        srv(SetSimulationState, '~/set_simulation_state', self.set_state_callback)
        srv(ResetSimulation, '~/reset_simulation', self.reset_callback)
        srv(GetEntities, '~/get_entities', self.entities_callback)
        srv(GetEntitiesStates, '~/get_entities_states', self.entities_states_callback)
        srv(GetEntityState, '~/get_entity_state', self.entity_state_callback)
        srv(SetEntityState, '~/set_entity_state', self.set_entity_state_callback)
        srv(GetEntityInfo, '~/get_entity_info', self.entity_info_callback)
        srv(GetEntityBounds, '~/get_entity_bounds', self.unsupported(
            'entity bounds: the model gives the trolley and the rider no extent'))
        srv(SpawnEntity, '~/spawn_entity', self.unsupported(
            'spawning: riders join the line by its dispatch parameters (dispatch.count, '
            "dispatch.interval_s), fixed for the node's life"))
        srv(DeleteEntity, '~/delete_entity', self.unsupported(
            'deleting: a rider leaves the line when unclipped at the landing (dispatch.'
            'unload_time_s)'))
        self._action = ActionServer(node, SimulateSteps, '~/simulate_steps', self._simulate,
                                    goal_callback=lambda goal: GoalResponse.ACCEPT,
                                    cancel_callback=lambda goal: CancelResponse.ACCEPT)
        self._stepper = _StepService(node, self)

    # --- the node's loop and state ---------------------------------------------------------
    @property
    def pending(self) -> bool:
        """Tell whether steps are asked for (the paused loop then takes them)."""
        return self.requests.pending

    def take_step(self, executor) -> None:
        """Take one step of the first request (the node's loop calls this while paused).

        In lockstep :attr:`_ready` first waits for the controller's answer to the state, as
        for a playing run; in the other modes the step is taken at once (no pacing).
        """
        requests = self.requests
        if requests.current() is None:
            return
        if self._node.simulation.params['sim.time_mode'] == 'lockstep' \
                and not self._ready(executor):
            if self.failed:  # the controller that was answering left
                requests.abort(FAILED, self._node.simulation.failure)
            return  # cancelled, played, stopped
        self._step()
        if self.failed:
            requests.abort(FAILED, f'the step failed ({self._node.simulation.failure})')
            return
        requests.stepped()
        serve(executor, 0.0)  # the action's feedback and a cancel, between steps

    def restarted(self) -> None:
        """End the steps asked for: the run restarted (a reset)."""
        self.requests.abort(FAILED, 'reset')

    def paused(self, paused: bool) -> None:
        """Note a pause or a play: playing ends the stop and the steps asked for."""
        if not paused:
            self.stopped = False
            self.requests.abort(FAILED, 'played')

    def ended(self, executor, reason: str | None, down: bool) -> None:
        """Answer the steps still asked for: the run loop ended."""
        if self.requests.pending:
            self.requests.abort(FAILED, f'the run ended ({reason or "stopped"})')
            if not down:
                serve(executor, 0.0)  # their answers

    @property
    def failed(self) -> bool:
        return self._node.simulation.stop_reason == RUN_FAILED

    @property
    def state(self) -> int:
        node = self._node
        if not node.paused:
            return SimulationState.STATE_PLAYING
        if self.stopped and node.simulation.k == 0:  # a step leaves the start: paused
            return SimulationState.STATE_STOPPED
        return SimulationState.STATE_PAUSED

    def features_callback(self, request, response):
        response.features.features = list(FEATURES)
        response.features.spawn_formats = []
        response.features.custom_info = (
            f'slide_sim {__version__}: one zipline; entities {", ".join(self._entities)}; '
            'ResetSimulation resets time and state together; docs/ros.md, "The simulation '
            'standard"')
        return response

    def get_state_callback(self, request, response):
        response.state.state = self.state
        _result(response.result, OK)
        return response

    def set_state_callback(self, request, response):
        node, target, now = self._node, request.state.state, self.state
        S, r = SimulationState, response.result
        if target == S.STATE_QUITTING:
            self.requests.abort(FAILED, 'quitting')
            node.request_stop()  # the loop ends after this service; the recording is finished
            _result(r, OK)
            return response
        if target not in (S.STATE_STOPPED, S.STATE_PLAYING, S.STATE_PAUSED):
            _result(r, UNSUPPORTED, f'state {target}: slide_sim has one world, always loaded')
            return response
        if target == now:
            _result(r, SetSimulationState.Response.ALREADY_IN_TARGET_STATE)
            return response
        if target == S.STATE_STOPPED:
            ok, text = node.restart()
            if not ok:
                _result(r, SetSimulationState.Response.STATE_TRANSITION_ERROR, text)
                return response
            node.set_paused(True)
            self.stopped = True
        elif target == S.STATE_PLAYING:
            if self.failed:
                _result(r, SetSimulationState.Response.STATE_TRANSITION_ERROR,
                        f'the run failed ({node.simulation.failure}): reset it first')
                return response
            node.set_paused(False)
        else:  # paused: from playing, or from stopped (paused at the start, no step taken)
            node.set_paused(True)
            self.stopped = False
        _result(r, OK)
        return response

    def reset_callback(self, request, response):
        scope = request.scope
        both = ResetSimulation.Request.SCOPE_TIME | ResetSimulation.Request.SCOPE_STATE
        if scope != ResetSimulation.Request.SCOPE_DEFAULT and scope & both != both:
            _result(response.result, UNSUPPORTED, f'scope {scope}: slide_sim resets time and '
                    'state together (SCOPE_DEFAULT, SCOPE_ALL or SCOPE_TIME | SCOPE_STATE)')
            return response
        ok, text = self._node.restart()
        _result(response.result, OK if ok else FAILED, '' if ok else text)
        return response

    # --- stepping -----------------------------------------------------------------------
    def can_step(self) -> str | None:
        """Why N steps cannot be taken now (None when they can)."""
        node = self._node
        if not node.paused:
            return 'the simulation is playing: pause it first (SetSimulationState)'
        if self.failed:
            return f'the run failed ({node.simulation.failure}): reset it first'
        return None

    async def _simulate(self, goal):
        """SimulateSteps: the steps of the goal, taken by the run loop, with feedback."""
        steps = goal.request.steps
        result = SimulateSteps.Result()
        why = self.can_step()
        if why is not None:
            goal.abort()
            _result(result.result, FAILED, why)
            return result
        state = {'wake': Future(), 'done': 0, 'end': None}

        def on_step(done):
            state['done'] = done
            wake(state)

        def finish(code, text):
            state['end'] = (code, text)
            wake(state)

        def wake(s):
            if not s['wake'].done():
                s['wake'].set_result(True)

        request = StepRequest(steps, on_step, finish)
        if steps == 0:
            finish(OK, '')
        else:
            self.requests.add(request)
        sent = 0
        while state['end'] is None:
            await state['wake']
            state['wake'] = Future()
            while sent < state['done']:  # one feedback per step, if several were taken
                sent += 1
                feedback = SimulateSteps.Feedback()
                feedback.completed_steps, feedback.remaining_steps = sent, steps - sent
                goal.publish_feedback(feedback)
            if goal.is_cancel_requested and not request.cancelled:
                request.cancelled = True  # the run loop drops it before its next step
        code, text = state['end']
        _result(result.result, code, text)
        if goal.is_cancel_requested:
            goal.canceled()
        elif code == OK:
            goal.succeed()
        else:
            goal.abort()
        return result

    # --- entities -----------------------------------------------------------------------
    def _names(self, filters) -> list[str] | str:
        """Return the entities matching ``filters``, or why the filter cannot be applied."""
        if filters.tags.tags:
            return 'tag filters: slide_sim entities have no tags'
        if filters.bounds.type != filters.bounds.TYPE_EMPTY:
            return 'bounds filters: the model gives the trolley and the rider no extent'
        try:
            pattern = re.compile(filters.filter) if filters.filter else None
        except re.error as exc:
            return f'filter {filters.filter!r}: not a regular expression ({exc})'
        categories = {c.category for c in filters.categories}
        return [name for name, entity in self._entities.items()
                if (pattern is None or pattern.search(name))
                and (not categories or entity.category in categories)]

    def entities_callback(self, request, response):
        names = self._names(request.filters)
        if isinstance(names, str):
            _result(response.result, UNSUPPORTED, names)
            return response
        response.entities = names
        _result(response.result, OK)
        return response

    def entities_states_callback(self, request, response):
        names = self._names(request.filters)
        if isinstance(names, str):
            _result(response.result, UNSUPPORTED, names)
            return response
        response.entities = names
        response.states = [self._fill_state(name, GetEntityState.Response().state)
                           for name in names]
        _result(response.result, OK)
        return response

    def entity_state_callback(self, request, response):
        if request.entity not in self._entities:
            _result(response.result, NOT_FOUND, self._unknown(request.entity))
            return response
        self._fill_state(request.entity, response.state)
        _result(response.result, OK)
        return response

    def entity_info_callback(self, request, response):
        if request.entity not in self._entities:
            _result(response.result, NOT_FOUND, self._unknown(request.entity))
            return response
        entity = self._entities[request.entity]
        response.info.category.category, response.info.description = (entity.category,
                                                                       entity.description)
        _result(response.result, OK)
        return response

    def _unknown(self, name: str) -> str:
        return f'no entity {name!r}: the entities are {", ".join(map(repr, self._entities))}'

    def _fill_state(self, name: str, state):
        """Fill an EntityState with the state last published (the node's frame)."""
        node = self._node
        entity = self._entities[name]
        values = node.emitter.rider_values(entity.index)  # the state last published
        state.header.frame_id = node.simulation.params['frame_id']
        state.header.stamp.sec, state.header.stamp.nanosec = values['clock']
        pose, twist, accel = state.pose, state.twist, state.acceleration
        key = 'trolley' if entity.kind == TROLLEY else 'payload'
        p = values[key + '_pose']
        v = values[key + '_twist']
        pose.position.x, pose.position.y, pose.position.z = p[:3]
        o = pose.orientation
        o.x, o.y, o.z, o.w = p[3:]
        twist.linear.x, twist.linear.y, twist.linear.z = v[:3]
        twist.angular.x, twist.angular.y, twist.angular.z = v[3:]
        if entity.kind == RIDER:  # the model's, as rider/acceleration publishes it
            accel.linear.x, accel.linear.y, accel.linear.z = values['rider_acceleration'][:3]
            accel.angular.x = accel.angular.y = accel.angular.z = NOT_READ
        else:
            accel.linear.x = accel.linear.y = accel.linear.z = NOT_READ
            accel.angular.x = accel.angular.y = accel.angular.z = NOT_READ
        return state

    def set_entity_state_callback(self, request, response):
        name, r = request.entity, response.result
        if name not in self._entities:
            _result(r, NOT_FOUND, self._unknown(name))
            return response
        if len(self._entities) > 2:
            _result(r, UNSUPPORTED, 'placing a rider among several: the riders are released '
                    'by dispatch.release_times or dispatch.interval_s, from initial.position')
            return response
        if self._entities[name].kind == RIDER:
            _result(r, UNSUPPORTED, "the rider hangs from the trolley: set the trolley's "
                    'state (its position and speed on the line)')
            return response
        code, text, start = self._placement(request.state)
        if start is None:
            _result(r, code, text)
            return response
        ok, text = self._node.restart(start)
        _result(r, OK if ok else FAILED, '' if ok else text)
        return response

    def _placement(self, state):
        """Check a trolley state; return (code, why, None) or (OK, '', a start function)."""
        node = self._node
        run = node.simulation
        invalid = SetEntityState.Response.INVALID_POSE
        p, q = state.pose.position, state.pose.orientation
        v, w = state.twist.linear, state.twist.angular
        numbers = (p.x, p.y, p.z, q.x, q.y, q.z, q.w, v.x, v.y, v.z, w.x, w.y, w.z)
        if not all(math.isfinite(x) for x in numbers):
            return invalid, 'the state holds a number that is not finite', None
        frame = run.params['frame_id']
        if state.header.frame_id not in ('', frame):
            return invalid, (f'frame {state.header.frame_id!r}: give the state in the '
                             f"node's frame {frame!r}"), None
        if abs(math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w) - 1.0) > 1e-3:
            return invalid, 'the orientation is not a unit quaternion', None
        try:
            candidate = run.validate({'initial.position': float(p.x)})
            f0, _ = solve_initial(candidate)
            ahead = candidate.replace({'initial.position': float(p.x) + TANGENT_STEP})
            behind = candidate.replace({'initial.position': float(p.x) - TANGENT_STEP})
            slope = (solve_initial(ahead)[0] - solve_initial(behind)[0]) / (2 * TANGENT_STEP)
        except (ParameterError, InitialConditionError) as exc:
            return invalid, f'x = {p.x:g} m is not on the line: {exc}', None
        if abs(p.y) > ON_CABLE or abs(p.z + f0) > ON_CABLE:
            return invalid, (f'off the cable: at x = {p.x:g} m the loaded cable holds the '
                             f'trolley at y = 0, z = {-f0:.3f} m (within {ON_CABLE:g} m)'), None
        if w.x or w.y or w.z:
            return FAILED, 'the trolley does not turn by itself: give no angular velocity', None
        norm = math.hypot(1.0, slope)
        tangent = (1.0 / norm, 0.0, -slope / norm)  # world (x, y, z) along the static path
        speed = v.x * tangent[0] + v.z * tangent[2]
        off = math.sqrt((v.x - speed * tangent[0]) ** 2 + v.y ** 2
                        + (v.z - speed * tangent[2]) ** 2)
        if off > ALONG_CABLE + ALONG_CABLE_RATIO * abs(speed):
            return FAILED, (f'the velocity points {off:.3f} m/s off the cable: the trolley '
                            'moves along it only'), None

        def start():
            # A start from the static state at x (the cable's shape under the trolley is
            # known at rest only), then the speed along the path; the next ResetSimulation
            # goes back to the node's initial.position.
            pending = run.pending
            run.accept(candidate)
            try:
                run.reset()
            finally:
                run.accept(pending)
            run.sim.set_velocity(speed / norm, speed * slope / norm)
        return OK, '', start

    def unsupported(self, why: str):
        """Return a callback that answers RESULT_FEATURE_UNSUPPORTED with ``why``."""
        def callback(request, response):
            _result(response.result, UNSUPPORTED, why)
            return response
        return callback

    def close(self) -> None:
        """Answer what waits, stop the step service's thread; safe to call twice."""
        self.requests.abort(FAILED, 'the node stopped')
        if self._stepper is not None:
            self._stepper.close()
            self._action.destroy()
            self._stepper = None


class _StepService:
    """``~/step_simulation`` on a node and thread of its own (see the module docstring)."""

    def __init__(self, node, standard: SimStandard):
        self._standard = standard
        self._sim = node
        name = node.get_fully_qualified_name()
        self._node = rclpy.create_node(f'{node.get_name()}_step_simulation',
                                       namespace=node.get_namespace(), context=node.context,
                                       start_parameter_services=False,
                                       enable_rosout=False)
        self._node.create_service(StepSimulation, f'{name}/step_simulation', self._callback)
        self._executor = SingleThreadedExecutor(context=node.context)
        self._executor.add_node(self._node)
        self._thread = threading.Thread(target=self._spin, name='step_simulation',
                                        daemon=True)
        self._thread.start()
        # A process that ends without close() (a script, an exception) must not end with this
        # thread inside rcl: the interpreter's finalisation would abort the process.
        atexit.register(self.close)

    def _spin(self) -> None:
        try:
            self._executor.spin()
        except (ExternalShutdownException, ShutdownException, _rclpy.RCLError):
            pass  # the context went down under the wait

    def _callback(self, request, response):
        standard = self._standard
        why = standard.can_step()
        if why is not None:
            _result(response.result, FAILED, why)
            return response
        if request.steps == 0:
            _result(response.result, OK)
            return response
        finished = threading.Event()
        end = []

        def finish(code, text):
            end.append((code, text))
            finished.set()
        # The paused loop sees it at its next service of the executor (within 0.05 s).
        standard.requests.add(StepRequest(request.steps, lambda done: None, finish))
        while not finished.wait(0.1):
            if not self._sim.context.ok():
                _result(response.result, FAILED, 'the node stopped')
                return response
        _result(response.result, *end[0])
        return response

    def close(self) -> None:
        """Stop the thread and the node; safe to call twice (and at exit)."""
        if self._node is None:
            return
        atexit.unregister(self.close)
        self._executor.shutdown(timeout_sec=1.0)
        self._thread.join(timeout=2.0)
        node, self._node = self._node, None
        node.destroy_node()


# What zipline_replay supports: the state of the playing file and stepping through it.
REPLAY_FEATURES = (
    SimulatorFeatures.SIMULATION_STATE_GETTING,
    SimulatorFeatures.SIMULATION_STATE_SETTING,
    SimulatorFeatures.SIMULATION_STATE_PAUSE,
    SimulatorFeatures.STEP_SIMULATION_SINGLE,
    SimulatorFeatures.STEP_SIMULATION_MULTIPLE,
)


class ReplayStandard:
    """The standard's state services on ``zipline_replay``: playing, paused, stepping.

    A step is what ``~/step`` plays: the next recorded message. A replay cannot be reset,
    stopped (rewound) or changed, and has no entities: those answers say
    RESULT_FEATURE_UNSUPPORTED. The node spins a SingleThreadedExecutor, so the step
    service's callback awaits each message the playing loop publishes (:meth:`played`).
    """

    def __init__(self, node):
        self._node = node
        self._played = None  # the Future the step service awaits
        srv = node.create_service
        srv(GetSimulatorFeatures, '~/get_simulator_features', self.features_callback)
        srv(GetSimulationState, '~/get_simulation_state', self.get_state_callback)
        srv(SetSimulationState, '~/set_simulation_state', self.set_state_callback)
        srv(StepSimulation, '~/step_simulation', self.step_callback)

    def features_callback(self, request, response):
        response.features.features = list(REPLAY_FEATURES)
        response.features.custom_info = (
            f'slide_sim {__version__} zipline_replay: a recording played back; a step is one '
            'recorded message')
        return response

    def _state(self) -> int:
        if self._node.playback.paused:
            return SimulationState.STATE_PAUSED
        return SimulationState.STATE_PLAYING

    def get_state_callback(self, request, response):
        response.state.state = self._state()
        _result(response.result, OK)
        return response

    def set_state_callback(self, request, response):
        target, S = request.state.state, SimulationState
        if target == S.STATE_QUITTING:
            self._node.stop_requested = True
            _result(response.result, OK)
        elif target not in (S.STATE_PLAYING, S.STATE_PAUSED):
            _result(response.result, UNSUPPORTED,
                    f'state {target}: a replay plays or pauses (it cannot be stopped, rewound '
                    'or reloaded)')
        elif target == self._state():
            _result(response.result, SetSimulationState.Response.ALREADY_IN_TARGET_STATE)
        else:
            self._node.playback.pause(target == S.STATE_PAUSED)
            _result(response.result, OK)
        return response

    def played(self) -> None:
        """Note that a message was played (or skipped): wake a step waiting for it."""
        if self._played is not None and not self._played.done():
            self._played.set_result(True)

    async def step_callback(self, request, response):
        playback = self._node.playback
        if not playback.paused:
            _result(response.result, FAILED, 'the replay is playing: pause it first')
            return response
        for done in range(request.steps):
            self._played = Future()
            if not playback.request_step():  # played meanwhile
                _result(response.result, FAILED,
                        f'the replay was played after {done} of {request.steps} steps')
                return response
            await self._played
            if self._node.finished:
                _result(response.result, FAILED,
                        f'the recording ended after {done + 1} of {request.steps} steps')
                return response
        _result(response.result, OK)
        return response
