<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ebts_ga</name>
  <version>0.1.0</version>
  <description>EBTS core (behavior tables, the simple GA and the two tasks' definitions; numpy, no ROS; kernels compiled by numba at build), the GA coordinator node that runs an evolution over simulator workers and records it as a rosbag2 bag (MCAP), the agent node that drives a robot or fingertip with an evolved table from its standard sensor topics, and the table tool.</description>
  <maintainer email="ebts@example.com">EBTS developers</maintainer>
  <license>Apache-2.0</license>

  <!-- setup.py: numba compiles the kernels ahead of time (ebts_ga/kernel_build.py); nothing imports it at run time -->
  <build_depend>python3-setuptools</build_depend>
  <build_depend>python3-numpy</build_depend>
  <build_depend>python3-numba</build_depend>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ebts_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-zstandard</exec_depend>
  <exec_depend>python3-lz4</exec_depend>
  <!-- pip only (no rosdep key; pinned in requirements.txt): mcap (the bag writer), rosbags (decodes and
       re-serializes CDR from the definitions a bag holds) -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-sympy</test_depend>  <!-- the oracle of the rule minimiser's tests -->
  <test_depend>python3-numba</test_depend>  <!-- the tests compile sin_cos just in time, beside the built kernels -->
  <!-- pip only: pytest-timeout, pytest-xdist, ruff, mypy; rosbags is also the tests' independent MCAP reader -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
