# Stand-in (tests only): the fields of control_msgs/msg/JointTolerance on jazzy.
string name
float64 position
float64 velocity
float64 acceleration
