"""Drive a simulator through the ROS simulation standard alone (``simulation_interfaces``).

    python examples/sim_standard_client.py [--node /zipline_sim] [--steps 10]

Written against the standard only (rclpy and simulation_interfaces, nothing of slide_sim), so
the same calls drive Gazebo (``--node /gzserver``) or any simulator that serves them. Against a
running ``zipline_sim`` it asks what the simulator supports, pauses it, steps it ``--steps``
steps, reads the trolley's state before and after, resets it, reads the state again and quits
the simulator; one JSON line per call on stdout, exit status 0 when every call answered OK.
:class:`StandardClient` is also what slide_sim's tests drive the node with.
"""

import argparse
import json
import sys
import time

import rclpy
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from simulation_interfaces.action import SimulateSteps
from simulation_interfaces.msg import Result, SimulationState
from simulation_interfaces.srv import (
    GetEntities,
    GetEntityInfo,
    GetEntityState,
    GetSimulationState,
    GetSimulatorFeatures,
    ResetSimulation,
    SetEntityState,
    SetSimulationState,
    StepSimulation,
)

SERVICES = {
    'get_simulator_features': GetSimulatorFeatures,
    'get_simulation_state': GetSimulationState,
    'set_simulation_state': SetSimulationState,
    'reset_simulation': ResetSimulation,
    'step_simulation': StepSimulation,
    'get_entities': GetEntities,
    'get_entity_state': GetEntityState,
    'set_entity_state': SetEntityState,
    'get_entity_info': GetEntityInfo,
}


class StandardClient:
    """Calls to one simulator's standard services, under ``prefix`` (e.g. ``/zipline_sim``)."""

    def __init__(self, prefix: str = '/zipline_sim', context=None):
        self.node = rclpy.create_node('sim_standard_client', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.clients = {name: self.node.create_client(kind, f'{prefix}/{name}')
                        for name, kind in SERVICES.items()}
        self.action = ActionClient(self.node, SimulateSteps, f'{prefix}/simulate_steps')

    def wait(self, timeout: float = 60.0, services=None) -> None:
        """Wait for the services (default: all, and the action); then for their answers.

        A server that sees our requests may not yet have matched our reply reader (DDS
        discovery), and a reply sent then is lost: so each service is called once with a
        request that changes nothing (StepSimulation with 0 steps) until it answers.
        """
        deadline = time.monotonic() + timeout
        names = list(self.clients) if services is None else list(services)
        for name in names:
            client = self.clients[name]
            if not client.wait_for_service(timeout_sec=max(0.0, deadline - time.monotonic())):
                raise TimeoutError(f'{client.srv_name}: no server within {timeout:g} s')
        if services is None and not self.action.wait_for_server(
                timeout_sec=max(0.0, deadline - time.monotonic())):
            raise TimeoutError('simulate_steps: no action server')
        for name in ('get_simulator_features', 'get_simulation_state', 'get_entities'):
            if name in names:
                self.call(name, retry=True)
        if 'step_simulation' in names:  # its default is 1 step: 0 is the one that changes nothing
            self.call('step_simulation', StepSimulation.Request(steps=0), retry=True)

    def call(self, name: str, request=None, timeout: float = 60.0, retry: bool = False):
        """Call service ``name``; ``retry`` sends the (idempotent) request again every 2 s."""
        client = self.clients[name]
        request = request if request is not None else client.srv_type.Request()
        deadline = time.monotonic() + timeout
        while True:
            future = client.call_async(request)
            resend = time.monotonic() + 2.0 if retry else deadline
            while not future.done() and time.monotonic() < min(resend, deadline):
                self.executor.spin_once(timeout_sec=0.01)
            if future.done():
                return future.result()
            if time.monotonic() >= deadline:
                raise TimeoutError(f'{client.srv_name}: no answer within {timeout:g} s')

    # --- the standard's calls -------------------------------------------------------------
    def features(self) -> list[int]:
        return list(self.call('get_simulator_features', retry=True).features.features)

    def state(self) -> int:
        return self.call('get_simulation_state', retry=True).state.state

    def set_state(self, state: int):
        request = SetSimulationState.Request()
        request.state.state = state
        return self.call('set_simulation_state', request).result

    def step(self, steps: int, timeout: float = 120.0):
        return self.call('step_simulation', StepSimulation.Request(steps=steps), timeout).result

    def reset(self, scope: int = ResetSimulation.Request.SCOPE_DEFAULT):
        return self.call('reset_simulation', ResetSimulation.Request(scope=scope)).result

    def entities(self) -> list[str]:
        return list(self.call('get_entities', retry=True).entities)

    def entity_state(self, entity: str):
        """Return (result, state) of ``entity``."""
        response = self.call('get_entity_state', GetEntityState.Request(entity=entity),
                             retry=True)
        return response.result, response.state

    def set_entity_state(self, entity: str, state):
        request = SetEntityState.Request(entity=entity)
        request.state = state
        return self.call('set_entity_state', request).result

    def simulate(self, steps: int, cancel_after: int | None = None, timeout: float = 120.0):
        """Run a SimulateSteps goal; cancel it after ``cancel_after`` feedbacks.

        Returns (status, result, feedback list of completed_steps).
        """
        feedback = []
        sent = self.action.send_goal_async(
            SimulateSteps.Goal(steps=steps),
            feedback_callback=lambda msg: feedback.append(msg.feedback.completed_steps))
        deadline = time.monotonic() + timeout
        self._spin_until(sent, deadline)
        handle = sent.result()
        if not handle.accepted:
            raise RuntimeError('SimulateSteps goal rejected')
        result = handle.get_result_async()
        cancelled = False
        while not result.done():
            if time.monotonic() > deadline:
                raise TimeoutError(f'SimulateSteps: no result within {timeout:g} s')
            self.executor.spin_once(timeout_sec=0.01)
            if cancel_after is not None and not cancelled and len(feedback) >= cancel_after:
                handle.cancel_goal_async()
                cancelled = True
        # Feedback and result travel apart, and rclpy's ActionClient drops the feedback of a
        # goal whose result it has: the last feedbacks may be missing from the list.
        return result.result().status, result.result().result.result, feedback

    def _spin_until(self, future, deadline: float) -> None:
        while not future.done():
            if time.monotonic() > deadline:
                raise TimeoutError('no answer')
            self.executor.spin_once(timeout_sec=0.01)

    def close(self) -> None:
        self.action.destroy()
        self.node.destroy_node()


def stamp(state) -> float:
    """Return the header stamp of an EntityState, s."""
    return state.header.stamp.sec + state.header.stamp.nanosec * 1e-9


def pose(state) -> dict:
    p, v = state.pose.position, state.twist.linear
    return {'t': stamp(state), 'x': p.x, 'y': p.y, 'z': p.z, 'vx': v.x, 'vy': v.y, 'vz': v.z}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--node', default='/zipline_sim',
                        help='the simulator node whose services to call')
    parser.add_argument('--steps', type=int, default=10, help='steps to take while paused')
    parser.add_argument('--timeout', type=float, default=60.0,
                        help='s to wait for the services')
    args = parser.parse_args(argv)
    rclpy.init()
    client = StandardClient(args.node)
    failures = 0

    def report(call, result=None, **values):
        nonlocal failures
        line = {'call': call, **values}
        if result is not None:
            line['result'] = result.result
            line['ok'] = result.result == Result.RESULT_OK
            if result.error_message:
                line['error'] = result.error_message
            failures += not line['ok']
        print(json.dumps(line), flush=True)

    try:
        client.wait(args.timeout)
        report('get_simulator_features', features=client.features())
        report('pause', client.set_state(SimulationState.STATE_PAUSED))
        report('get_simulation_state', state=client.state())
        result, before = client.entity_state('trolley')
        report('trolley_before', result, **pose(before))
        report('step', client.step(args.steps), steps=args.steps)
        result, after = client.entity_state('trolley')
        report('trolley_after', result, **pose(after))
        report('reset', client.reset())
        result, again = client.entity_state('trolley')
        report('trolley_reset', result, **pose(again))
        report('quit', client.set_state(SimulationState.STATE_QUITTING))
    except TimeoutError as exc:
        print(json.dumps({'call': 'timeout', 'error': str(exc)}), flush=True)
        failures += 1
    finally:
        client.close()
        rclpy.try_shutdown()
    return 1 if failures else 0


if __name__ == '__main__':
    sys.exit(main())
