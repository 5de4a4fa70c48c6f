<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<!-- ament registration of the Python package liftoff_warning (the project's main
     pyproject.toml), so that `ros2 run liftoff_warning liftoff_warning_node` finds
     <prefix>/lib/liftoff_warning/liftoff_warning_node. Installed with the registration
     marker by msg_schemas/CMakeLists.txt (setuptools skips data-files in editable installs). -->
<package format="3">
  <name>liftoff_warning</name>
  <version>0.1.0</version>
  <description>On-board trailer inner-wheel liftoff warning for tractor-semitrailers (ROS 2 Jazzy), after Li (2001).</description>
  <maintainer email="liftoff-warning@example.invalid">liftoff-warning maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>liftoff_msgs</exec_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
