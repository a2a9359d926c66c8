# Parameters of the tde_fuzzy_controller node (ros2 run tde_fuzzy_controller controller
# --ros-args --params-file config/controller.yaml). Values are the paper's (section 3).
# All but `joints` can be changed while running with `ros2 param set`; a rejected value
# leaves the running controller untouched and the reason is returned.
tde_fuzzy_controller:
  ros__parameters:
    # Order of every per-joint array below and of /effort_controller/commands.
    joints: [waist, shoulder, elbow]
    # Control law: tdc = Hsia's time-delay control, eq. (9).
    law: tdc
    # Desired error dynamics e'' + KD e' + KP e = 0, per joint (1/s^2, 1/s).
    kp: [100.0, 100.0, 100.0]
    kd: [20.0, 20.0, 20.0]
    # Constant inertia estimate M-bar, diagonal, kg m^2.
    m_bar: [0.789, 0.713, 0.357]
    # Symmetric torque limits, N m (the AT2's continuous motor torque x 120).
    effort_limits: [76.0, 76.0, 38.0]
    # L = 1 / control_rate; a faster /joint_states stream is decimated to it.
    control_rate: 500.0
    # Seed of tau(t-L) at activation: joint_state (reported effort) or zero.
    initial_effort: joint_state
    # Built-in reference: every joint goes out to each displacement and back, each move a
    # quintic of move_duration s, starting from the position at activation.
    trajectory:
      targets_deg: [30.0, 45.0]
      move_duration: 5.0
