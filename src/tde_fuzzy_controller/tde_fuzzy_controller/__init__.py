"""Model-free TDE control of robot arms: ROS-free core and the ROS 2 controller node."""
