"""ament_python package slide_sim; also installs with pip into a virtualenv."""

from glob import glob
import os

from setuptools import find_packages, setup

PACKAGE = 'slide_sim'


def version() -> str:
    with open(os.path.join(PACKAGE, '__init__.py'), encoding='utf-8') as stream:
        for line in stream:
            if line.startswith('__version__'):
                return line.split('=')[1].strip().strip("'")
    raise RuntimeError('no __version__ in slide_sim/__init__.py')


setup(
    name=PACKAGE,
    version=version(),
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', sorted(glob('config/*.yaml'))),
        ('share/' + PACKAGE + '/config/foxglove', sorted(glob('config/foxglove/*.json'))),
        ('share/' + PACKAGE + '/config/campaigns', sorted(glob('config/campaigns/*.yaml'))),
        ('share/' + PACKAGE + '/config/designs', sorted(glob('config/designs/*.yaml'))),
        ('share/' + PACKAGE + '/launch', sorted(glob('launch/*.launch.py'))),
    ],
    # ROS (rclpy, message packages) comes from apt on a ROS install, or from the pinned wheels
    # in requirements.txt here; it is deliberately not listed.
    install_requires=['setuptools', 'numpy', 'scipy', 'PyYAML', 'numba'],
    zip_safe=True,
    maintainer='slide_sim developers',
    maintainer_email='dev@slide-sim.local',
    description='Zipline simulator: a body sliding along an elastic cable, as a ROS 2 package',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'slide_sim = slide_sim.cli:program',
            'zipline_sim = slide_sim.ros.zipline_sim:main',
            'zipline_replay = slide_sim.ros.zipline_replay:main',
            'brake_controller = slide_sim.ros.brake_controller:main',
        ],
    },
)
