<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tf2_msgs</name>
  <version>0.36.14</version>
  <description>The messages of ROS 2 Jazzy's tf2_msgs (TFMessage, TF2Error) from their standard
    definitions, built by sa-qd because no pip wheel of tf2_msgs exists; type hashes equal the
    real package's (checked against rosbags' Jazzy type store). Its service and action are left out.</description>
  <maintainer email="sa-qd@example.org">sa-qd developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>geometry_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
