<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>control_msgs</name>
  <version>0.0.0</version>
  <description>Test-only stand-in for ros-controls' control_msgs: only the
    FollowJointTrajectory action and its tolerance messages, with jazzy's fields, so that the
    system tests can run tde_fuzzy_controller's control_msgs adapter where control_msgs is
    not installed (the PyPI wheels). Built by test/test_control_msgs_adapter.py into a
    temporary folder; never installed with the workspace (COLCON_IGNORE above).</description>
  <maintainer email="dev@tde-fuzzy.example">TDE-Fuzzy developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>action_msgs</depend>
  <depend>builtin_interfaces</depend>
  <depend>std_msgs</depend>
  <depend>trajectory_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
