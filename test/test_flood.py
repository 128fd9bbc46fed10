"""A flood of brake commands: a step still takes the newest valid one, and no step is lost.

Behaviour only (the step rate a flood leaves is a machine figure: ``bench/flood.py`` and
bench/RESULTS.md). The flood comes from ``bench/flooder.py`` in a process of its own; the
simulator and the test's controller run in this process, on a DDS domain of their own with
the flooder (it is killed at the end). The flood's rate is one the node takes even on a loaded
machine: brake/command is one keep-last queue for every publisher, so a flood faster than the
node can take pushes out commands before they are taken, a controller's valid answer among
them (no QoS at the reader can prevent that: Jazzy's rclpy has no content filter); then no
node could hold every answer, and the test would measure the machine.
"""

import os
import signal
import subprocess
import sys
import time

from conftest import REPO
from geometry_msgs.msg import PoseStamped
import pytest
import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Float64

from slide_sim.core.params import SPEC_BY_NAME
from slide_sim.core.params_file import load_params_file
from slide_sim.core.units import SIM_EPOCH_NS
from slide_sim.messages import qos
from slide_sim.ros.domains import free_domain
from slide_sim.ros.serve import EXECUTORS, make_executor
from slide_sim.ros.zipline_sim import ZiplineSim
from slide_sim.topic_names import BRAKE_COMMAND, TROLLEY_POSE

CONFIG = os.path.join(REPO, 'config', 'zipline.yaml')
FLOODER = os.path.join(REPO, 'bench', 'flooder.py')
OFFSET = 1000.0  # the test controller answers the state at t with OFFSET + t N
FLOOD_RATE = 300.0  # invalid commands a second: three per step at 100 Hz

# A task that queues itself again whenever it runs: an inflow that never ends, in the
# executor's own queue (no DDS timing), for serve() to return from.
REFILL = """
import sys
import rclpy
from rclpy.context import Context
from rclpy.node import Node
from slide_sim.ros.serve import make_executor, serve
ctx = Context()
rclpy.init(context=ctx)
node = Node('refill', context=ctx)
ex = make_executor(ctx, sys.argv[1])
ex.add_node(node)
serve(ex, 0.0)
ran = []
def refill():
    ran.append(1)
    ex.create_task(refill)
ex.create_task(refill)
serve(ex, 0.0)
print(len(ran))
rclpy.try_shutdown(context=ctx)
"""


@pytest.mark.parametrize('kind', EXECUTORS)
def test_serve_returns_under_an_inflow_that_never_ends(kind):
    """A late step's serve(..., 0) takes what is ready and returns, however much follows.

    Before, with the events executor, it ran until the queue was empty, which an inflow
    faster than the callbacks never lets happen: the step waited for the flood.
    """
    proc = subprocess.run([sys.executable, '-c', REFILL, kind], capture_output=True,
                          text=True, timeout=30)
    assert proc.returncode == 0, proc.stderr[-2000:]
    ran = int(proc.stdout.split()[-1])
    if kind == 'events':
        # What was queued before the call (one task), what queued itself before the end of
        # the call was seen (the done callback of serve's marker goes through the queue), and
        # the one callback more that a late step's service waits for (serve.ANSWER_WAIT).
        assert 1 <= ran <= 3, ran
    else:
        assert ran >= 1, ran


class Answerer(Node):
    """Answers each trolley/pose stamp once with ``OFFSET + t``: a distinct valid command."""

    def __init__(self, **kwargs):
        super().__init__('answerer', **kwargs)
        self.answers = {}
        self._pub = self.create_publisher(Float64, BRAKE_COMMAND, qos.command_qos())
        self.create_subscription(PoseStamped, TROLLEY_POSE, self.pose, qos.state_qos())

    def pose(self, msg: PoseStamped) -> None:
        ns = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        if ns in self.answers:
            return  # a lockstep re-send of a state answered already
        self.answers[ns] = OFFSET + (ns - SIM_EPOCH_NS) * 1e-9
        self._pub.publish(Float64(data=self.answers[ns]))


@pytest.mark.timeout(180)
@pytest.mark.parametrize('kind', EXECUTORS)
def test_lockstep_under_a_flood_takes_every_answer_at_its_step(kind):
    """A flood of invalid commands next to a lockstep controller changes no step.

    Every step holds the controller's answer to the state before it (the newest valid
    command), no step times out or is skipped, and the flood did reach the node.
    """
    domain = free_domain()
    ctx = Context()
    rclpy.init(context=ctx, args=['test'], domain_id=domain)
    flooder = None
    try:
        values = {**load_params_file(CONFIG), 'sim.time_mode': 'lockstep', 'sim.rate': 100.0,
                  'sim.duration': 1.0, 'record.enabled': False,
                  'brake.command_timeout': 0.0, 'sim.lockstep_timeout': 5.0}
        sim = ZiplineSim(context=ctx, parameter_overrides=[
            Parameter(k, value=SPEC_BY_NAME[k].coerce(v)) for k, v in values.items()])
        ctl = Answerer(context=ctx)
        ex = make_executor(ctx, kind)
        ex.add_node(sim)
        ex.add_node(ctl)
        run = sim.simulation
        held = []
        step = run.step

        def recorded_step():
            held.append((run.t, run.brake.value))
            step()
        run.step = recorded_step
        flooder = subprocess.Popen(
            [sys.executable, FLOODER, str(FLOOD_RATE), '120', '0.0', 'invalid'],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
            env={**os.environ, 'ROS_DOMAIN_ID': str(domain)})
        deadline = time.monotonic() + 60.0
        while run.brake.rejected < 10:  # the flood is on before the first state goes out
            assert time.monotonic() < deadline, 'the flood never reached the node'
            ex.spin_once(timeout_sec=0.05)
        before = run.brake.rejected
        assert sim.run(ex) == 0
        refused = run.brake.rejected - before
        assert run.k == 100 and len(held) == 100            # every step, none skipped
        assert sim.lockstep.timeouts == 0
        wrong = [(t, v) for t, v in held if abs(v - (OFFSET + t)) > 1e-6]
        assert not wrong, (len(wrong), wrong[:5])           # each the answer to its state
        assert refused > 0                                  # the flood went on meanwhile
        ex.shutdown()
        ctl.destroy_node()
        sim.destroy_node()
    finally:
        if flooder is not None:
            os.killpg(flooder.pid, signal.SIGKILL)
            flooder.wait()
        rclpy.try_shutdown(context=ctx)
