<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>slide_sim</name>
  <version>0.1.0</version>
  <description>
    Zipline simulator: a body, optionally on a rigid-body pendulum and braked, sliding along an
    elastic cable between two supports (Kozar and Toric Malic, 2014). A physics core without
    ROS, a ROS 2 node with real, accelerated, as-fast-as-possible and lockstep time, MCAP
    recording, replay and analysis.
  </description>
  <maintainer email="dev@slide-sim.local">slide_sim developers</maintainer>
  <license>Apache-2.0</license>

  <!-- Every package the code imports. Keys: ROS package names (rosdistro jazzy), system keys
       from rosdistro's rosdep/base.yaml and rosdep/python.yaml; "-pip" and mcap-ros2-support
       resolve to pip installs there. -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <!-- /tf is published live where tf2_msgs is installed (every ROS install); it is recorded
       without it. -->
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <!-- MCAP recording and reading: the pip key mcap-ros2-support installs mcap_ros2 and, as its
       declared requirement, the mcap package (there is no separate rosdep key for mcap), which
       requires zstandard and lz4 (recording/mcap_writer.py compresses chunks with them). -->
  <exec_depend>mcap-ros2-support</exec_depend>
  <!-- launch/*.launch.py import launch and launch_ros; ros2launch gives `ros2 launch`. -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ros2launch</exec_depend>
  <!-- Design campaigns (slide_sim campaign). pandas and tqdm have rosdep keys. Dask,
       distributed and pyarrow have none in ros/rosdistro rosdep/python.yaml (checked at its
       2026-08 head): Debian/Ubuntu ship python3-dask and python3-distributed (keys to
       contribute under those names), pyarrow only as a pip package (a python3-pyarrow-pip
       key). Until those keys exist, requirements.txt installs them with pip; an unresolvable
       key here would make `rosdep install` fail for everything else. -->
  <exec_depend>python3-pandas</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- Calibration (slide_sim calibrate) reads GPX tracks: rosdistro's rosdep/python.yaml key
       python3-gpxpy (debian, fedora, opensuse, ubuntu). -->
  <exec_depend>python3-gpxpy</exec_depend>
  <!-- Design search (slide_sim design) runs pymoo's NSGA-II. No rosdep key: Debian ships no
       python3-pymoo (apt-cache search pymoo: nothing) and no python3-pymoo(-pip) key turned up
       in rosdistro's rosdep/python.yaml; requirements.txt installs it with pip until a
       python3-pymoo-pip key exists (an unresolvable key would fail rosdep install). -->

  <test_depend>python3-pytest</test_depend>
  <!-- every test's time limit (setup.cfg's timeout); and the workers of `make test`
       (pytest -n; colcon test runs without them unless its pytest-args option says -n N).
       rosdistro's rosdep/python.yaml keys. -->
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>python3-pytest-xdist</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-sympy</test_depend>
  <!-- the independent MCAP reader the recording tests decode with -->
  <test_depend>python3-rosbags-pip</test_depend>
  <test_depend>python3-matplotlib</test_depend>
  <test_depend>python3-colcon-common-extensions</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
