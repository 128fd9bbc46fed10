"""The controller-braked line: the README's harness example, run as written.

``config/zipline_controlled.yaml`` is the line the closed-loop examples use: an active brake
zone 300-560 m (the example controller's zone defaults), an EAD at 565 m, the end stop and a
landing zone 550-590 m, and no passive arrest device that would brake the rider before the
controller can.  On the default line (``config/zipline.yaml``) the arrest device at 505 m
stops a rider long before 560 m, so the README's example there never got to its position.
"""

import os

from conftest import REPO
from rclpy.parameter import Parameter

from slide_sim.control import braking_curve
from slide_sim.core.params_file import load_params_file
from slide_sim.ros.brake_controller import BrakeController
from slide_sim.testing import closed_loop

CONTROLLED = os.path.join(REPO, 'config', 'zipline_controlled.yaml')


def test_the_controller_zone_defaults_match_the_controlled_line():
    line = load_params_file(CONTROLLED)
    defaults = braking_curve.validate()
    assert not line.get('arrest.enabled', False) and not line.get('magnetic_brake.enabled',
                                                                     False)
    # The zone ends before the EAD and inside the landing zone, where the controller holds.
    assert defaults['zone.stop'] < line['ead.position']
    assert line['landing.start'] <= defaults['zone.stop'] <= line['landing.end']
    assert defaults['zone.hold']
    launch = open(os.path.join(REPO, 'launch', 'closed_loop.launch.py'), encoding='utf-8').read()
    assert "'zipline_controlled.yaml'" in launch


def test_the_readme_harness_example_reaches_its_position():
    # README, "Testing a brake controller": a 150 kg rider, the example controller with the
    # line's declared settings (control.settings: its braking curve ends at 515 m, before the
    # rope's loaded low point), until the trolley passes 514 m.
    from slide_sim.control.declared import settings_of
    from slide_sim.core.params_file import load_params_file
    settings = settings_of(load_params_file(CONTROLLED))
    assert settings['zone.stop'] == 515
    with closed_loop({'body.mass': 150.0, 'brake.max_force': 3000.0},
                     params_file=CONTROLLED) as loop:
        ctl = BrakeController(context=loop.context, parameter_overrides=[
            Parameter('use_sim_time', value=True), Parameter('rider.mass', value=155.0),
            *(Parameter(k, value=float(v)) for k, v in settings.items())])
        result = loop.run(ctl, until='position', position=514.0, time_limit=120.0)
        ctl.destroy_node()
    assert result.x[-1] >= 514.0
    assert result.summary['rider_max_decel_before_arrival_g'] <= 0.6
    assert result.speed[-1] * 3.6 <= 10.0
