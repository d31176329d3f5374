<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>fowt_control</name>
  <version>0.1.0</version>
  <description>FOWT control laws (pitch PD of Eq. 36, roll loops, chirp excitation), controller node, ARX/OE identification, analysis, studies, the fowt command-line tool and the graph launch (fowt launch, launch/fowt.launch.py).</description>
  <maintainer email="fowt-sim@example.org">FOWT simulator developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>fowt_msgs_py</exec_depend>
  <exec_depend>fowt_sim</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-jinja2</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-pyarrow</exec_depend>
  <exec_depend>python3-dask</exec_depend>
  <exec_depend>python3-distributed</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- python-control and fatpack (the DELs' rainflow count) have no rosdep key: pip (requirements.txt) -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
