<?xml version="1.0"?>
<package format="2">
  <name>sag_msgs</name>
  <version>0.0.0</version>
  <description>sag's own messages: the lock-step protocol between a sag-hal robot served over ROS (sag_ros::LockstepServer) and BaxterDriver in lock-step mode.</description>
  <maintainer email="ros@example.invalid">sag developers</maintainer>
  <license>MIT OR Apache-2.0</license>
</package>
