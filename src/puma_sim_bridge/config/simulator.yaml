# Parameters of the puma_sim node (ros2 run puma_sim_bridge sim --ros-args --params-file
# config/simulator.yaml): a 3-DOF PUMA-type arm standing in for the Samsung Faraman AT2.
# Physical values are read at start-up (read-only while running).
puma_sim:
  ros__parameters:
    mode: lockstep            # lockstep (deterministic, as fast as possible) | realtime
    rate: 500.0               # Hz: one /joint_states message per control period
    substep: 0.0005           # s, physics step (4 per 2 ms period), zero-order hold between
    gravity: 9.81             # m/s^2
    payload_mass: 3.0         # kg at the forearm tip (the AT2's maximum payload)
    # Reflected rotor inertia Jm * 120^2 at each joint, kg m^2.
    armature: [0.5, 0.5, 0.25]
    # Friction at the joint: viscous (N m s/rad), Coulomb and breakaway (N m), Stribeck
    # velocity (rad/s). friction_enabled: false removes Coulomb/stiction, keeps viscous.
    viscous: [3.0, 3.0, 1.5]
    coulomb: [6.0, 6.0, 3.0]
    stiction: [7.5, 7.5, 3.75]
    stribeck_velocity: 0.01
    friction_enabled: true
    effort_limits: [76.0, 76.0, 38.0]     # N m, commands are clipped to these
    encoder_resolution: 6.391586616190171e-06   # rad = 2 pi / (8192 * 120), 3.66e-4 deg
    position_lower: [-2.9670597283903604, -2.356194490192345, -2.6179938779914944]  # -170/-135/-150 deg
    position_upper: [2.9670597283903604, 2.356194490192345, 2.6179938779914944]     # rad
    initial_positions: [0.0, 0.0, 0.0]          # rad
    m_bar: [0.789, 0.713, 0.357]                # for the ground-truth ||I - M^-1 Mbar||
    command_timeout: 0.01          # s, realtime: older command -> zero torque
    lockstep_resend_timeout: 1.0   # s, lockstep: re-send the state if no command came
    hold_at_start: true            # brake holds the arm until the first command
    autostart: true                # false: wait for a call of /puma_sim/start
    executor: events               # events (measured fastest) | single_threaded
    timing_period: 1.0             # s, realtime: period of the /puma_sim/timing report
    pause_at: 0.0                  # s, lockstep: pause before this stamp until ~/resume; 0: never
