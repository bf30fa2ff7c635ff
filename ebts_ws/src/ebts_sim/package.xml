<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ebts_sim</name>
  <version>0.1.0</version>
  <description>PyBullet physics of the EBTS tasks (collective transport, multi-fingered hand): batched evaluators, the simulator worker node, the live world node for deployed agents, and the evolve and render tools.</description>
  <maintainer email="ebts@example.com">EBTS developers</maintainer>
  <license>Apache-2.0</license>

  <!-- setup.py: numba compiles the kernels ahead of time (ebts_ga.kernel_build); nothing imports it at run time -->
  <build_depend>ebts_ga</build_depend>
  <build_depend>python3-setuptools</build_depend>
  <build_depend>python3-numpy</build_depend>
  <build_depend>python3-numba</build_depend>
  <build_depend>python3-llvmlite</build_depend>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ebts_msgs</exec_depend>
  <exec_depend>ebts_ga</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <!-- pip only (no rosdep key; pinned in requirements.txt): pybullet -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
