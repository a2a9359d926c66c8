<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tde_ros_utils</name>
  <version>0.1.0</version>
  <description>Executor choice and clean SIGINT/SIGTERM handling shared by the nodes of the TDE-Fuzzy workspace, the interpreter of their parameter schemas (generate_parameter_library's YAML format), the package-dependency check of its packages, and the rclpy test harness of their node tests.</description>
  <maintainer email="dev@tde-fuzzy.example">TDE-Fuzzy developers</maintainer>
  <license>Apache-2.0</license>
  <!-- Exactly what the code imports (test_package_xml.py checks it). -->
  <exec_depend>domain_coordinator</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rclpy</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>std_msgs</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
