"""The ROS layer of the controller: its parameters and the node (rclpy, message packages)."""
