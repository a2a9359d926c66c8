# Tolerance of one joint, field for field as control_msgs/msg/JointTolerance (jazzy), so that
# a FollowJointTrajectory goal of either package converts by name alone.
# 0: not given here, the controller's default (constraints.* parameters) applies;
# -1: erased, the joint is not checked; > 0: the bound (|desired - measured|).

string name
float64 position      # rad
float64 velocity      # rad/s
float64 acceleration  # rad/s^2 (accepted, not checked: the controller measures no acceleration)
