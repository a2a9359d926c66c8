"""Recording ROS 2 bags (mcap) without rosbag2, and reading them back."""
