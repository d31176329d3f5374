<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>fowt_sim</name>
  <version>0.1.0</version>
  <description>Control-oriented FOWT model (NREL 5-MW on the ITI barge): model core, disturbances, plant and disturbance nodes, MCAP recorder and replayer (the graph launch is in fowt_control).</description>
  <maintainer email="fowt-sim@example.org">FOWT simulator developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>fowt_msgs_py</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-threadpoolctl</exec_depend>
  <!-- the recorder's mcap and mcap-ros2-support have no rosdep key: pip (see docker/Dockerfile) -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
