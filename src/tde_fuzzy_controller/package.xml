<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tde_fuzzy_controller</name>
  <version>0.1.0</version>
  <description>Model-free TDE control of robot arms in torque mode: TDC and the TDE-Fuzzy controller with its comparison laws. The controller alone: no simulator, no tooling.</description>
  <maintainer email="dev@tde-fuzzy.example">TDE-Fuzzy developers</maintainer>
  <license>Apache-2.0</license>
  <!-- core/_step3.c is built against numpy's C headers (setup.py). -->
  <build_depend>python3-numpy</build_depend>
  <!-- Exactly what the code imports (test_package_xml.py checks it). launch/sim_demo.launch.py
       also starts puma_sim_bridge's simulator: that demo needs it installed, the controller
       does not, so it is no dependency. -->
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <!-- Optional: ~/follow_joint_trajectory serves its type where it is installed. -->
  <exec_depend>control_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>tde_msgs</exec_depend>
  <exec_depend>tde_ros_utils</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>

  <test_depend>action_msgs</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-scikit-fuzzy-pip</test_depend>
  <test_depend>python3-yaml</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
