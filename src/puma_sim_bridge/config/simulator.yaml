# Parameters of the puma_sim node (ros2 run puma_sim_bridge sim --ros-args --params-file
# config/simulator.yaml). Values are read at start-up (read-only while running).
# The robot's per-joint values (armature, friction, effort and joint limits, encoder,
# initial position, payload, m_bar) come from its robot YAML, for the AT2
# puma_sim_bridge/robots/at2.yaml; set any of them here, or with -p, to override it.
puma_sim:
  ros__parameters:
    robot: at2                # at2 (the paper's arm) | kuka_iiwa | panda | a .yaml or .urdf
    mode: lockstep            # lockstep (deterministic, as fast as possible) | realtime
    rate: 500.0               # Hz: one /joint_states message per control period
    substep: 0.0005           # s, physics step (4 per 2 ms period), zero-order hold between
    gravity: 9.81             # m/s^2
    friction_enabled: true    # false removes Coulomb/stiction (viscous stays)
    command_timeout: 0.01          # s, realtime: older command -> zero torque
    lockstep_resend_timeout: 1.0   # s, lockstep: re-send the state if no command came
    lockstep_first_resend_timeout: 1.0   # s, the same for state 0 (a start-up loss)
    hold_at_start: true            # brake holds the arm until the first command
    autostart: true                # false: wait for a call of /puma_sim/start
    executor: events               # events (measured fastest) | single_threaded
    timing_period: 1.0             # s, realtime: period of the /puma_sim/timing report
    pause_at: 0.0                  # s, lockstep: pause before this stamp until ~/resume; 0: never
    # The actuator (README, The actuator), every option off: rigid joints, ideal torque.
    current_loop_bandwidth: 0.0    # Hz, current loop as a first-order lag; 0: none
    transport_delay: 0.0           # s, a whole number of substeps; 0: none
    joint_stiffness: [0.0]         # N m/rad, one or one per joint; 0: rigid joints
    joint_damping: [0.0]           # N m s/rad, with joint_stiffness
    encoder_side: motor            # motor (the AT2's) | link, for compliant joints
    torque_noise: [0.0]            # N m, std of white torque noise per substep
    torque_ripple: [0.0]           # N m, amplitude of A sin(c theta_motor)
    torque_ripple_cycles: [0.0]    # c, ripple cycles per joint revolution
    encoder_noise: 0.0             # rad, std of noise before quantization
    noise_seed: 0                  # seed of both noises (a reset restarts them)
