<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>sepso_planner</name>
  <version>0.1.0</version>
  <description>Real-time path planner for dynamic 2-D scenes (SEPSO: self-evolving particle swarm optimisation)</description>
  <maintainer email="maintainers@sepso-planner.invalid">sepso_planner maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-torch</exec_depend>
  <!-- the map's distance transform, and reading map_server images -->
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <!-- the demo's pictures and the evolver's curve -->
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- the evolver's progress bar -->
  <exec_depend>python3-tqdm</exec_depend>
  <!-- the demo's independent collision check (sepso_planner/demo/shapely_check.py) -->
  <exec_depend>python3-shapely</exec_depend>
  <!-- The demo's MCAP bag (sepso_planner/demo/bag.py) uses the Python package mcap, which has no
       rosdep key: pip install mcap (requirements.txt pins it). -->
  <!-- The evolver's Ray backend (sepso_planner/evolver/ray_backend.py, imported only when evolve runs on Ray)
       uses Ray, which has no rosdep key: pip install ray (requirements.txt pins it). Optional: the
       planner node and the local evolver never import it. -->
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <!-- launch/sepso_demo.launch.py -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <!-- Tests and benchmarks only. The benchmarks (bench/, not installed) also use OMPL's
       Python bindings, which have no rosdep key: requirements.txt installs them with pip. -->
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-jsonschema</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
