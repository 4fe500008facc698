<?xml version="1.0"?>
<package format="3">
  <name>glass_sim_node</name>
  <version>0.1.0</version>
  <description>pybullet world for glass_fracture: contacts out, shards in, poses streamed.</description>
  <maintainer email="dev@glass-fracture.invalid">glass_fracture developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>glass_fracture_msgs_py</exec_depend>
  <exec_depend>glass_fracture_api</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <export><build_type>ament_python</build_type></export>
</package>
