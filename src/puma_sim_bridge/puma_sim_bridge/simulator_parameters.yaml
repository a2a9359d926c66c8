# Parameters of the puma_sim node, in generate_parameter_library's format, read by
# tde_ros_utils.parameter_schema: declaration, validation, `ros2 param describe` and the
# README table come from here. The robot's defaults equal RobotParams' (test_config_yaml.py);
# its cross-field rules (stiction >= coulomb, lower < upper) stay in RobotParams.validate,
# the substep dividing the period and pause_at lying ahead in the node.
puma_sim:
  robot:
    type: string
    default_value: at2
    description: 'The simulated robot: a preset (at2, kuka_iiwa, panda), a robot YAML (path
      ending .yaml) or a URDF (.urdf; then every per-joint value below must be given). The
      per-joint values and the payload default to the robot''s, from its robot YAML
      (puma_sim_bridge/robots/<preset>.yaml; the defaults shown are the AT2''s).'
    read_only: true
    validation:
      not_empty<>: []
  substep:
    type: double
    default_value: 0.0005
    description: Physics step, s (4 per 2 ms period, zero-order hold of the command between).
    read_only: true
    additional_constraints: divides the control period 1/rate
    validation:
      gt<>: [0.0]
  gravity:
    type: double
    default_value: 9.81
    description: Gravitational acceleration (along -z), m/s^2.
    read_only: true
    validation:
      gt_eq<>: [0.0]
  payload_mass:
    type: double
    default_value: 3.0
    description: 'Mass of the payload at the tool tip, kg (the AT2''s maximum: 3 kg; each
      robot''s default is in its robot YAML). May be changed while running: takes effect at
      the next step, the state kept (a payload step).'
    validation:
      bounds<>: [0.0, 10.0]
  armature:
    type: double_array
    default_value: [0.5, 0.5, 0.25]
    description: Reflected rotor inertia Jm N^2 per joint, kg m^2.
    read_only: true
    additional_constraints: one per joint of the robot
    validation:
      size_gt<>: [0]
      gt<>: [0.0]
  viscous:
    type: double_array
    default_value: [3.0, 3.0, 1.5]
    description: Viscous friction per joint, N m s/rad (always on).
    read_only: true
    validation:
      size_gt<>: [0]
      gt_eq<>: [0.0]
  coulomb:
    type: double_array
    default_value: [6.0, 6.0, 3.0]
    description: Coulomb (kinetic) friction per joint, N m.
    read_only: true
    validation:
      size_gt<>: [0]
      gt_eq<>: [0.0]
  stiction:
    type: double_array
    default_value: [7.5, 7.5, 3.75]
    description: Breakaway (static) friction per joint, N m.
    read_only: true
    additional_constraints: '>= coulomb on every joint'
    validation:
      size_gt<>: [0]
      gt_eq<>: [0.0]
  stribeck_velocity:
    type: double
    default_value: 0.01
    description: Stribeck velocity, rad/s; one value for every joint, or a list, one per joint.
    read_only: true
    dynamic_typing: true
    validation:
      gt<>: [0.0]
  friction_enabled:
    type: bool
    default_value: true
    description: 'Coulomb, Stribeck and stiction friction on; false: off (viscous friction
      stays).'
    read_only: true
  effort_limits:
    type: double_array
    default_value: [76.0, 76.0, 38.0]
    description: Joint torque limits, N m; commands are clipped to them.
    read_only: true
    validation:
      size_gt<>: [0]
      gt<>: [0.0]
  encoder_resolution:
    type: double
    default_value: 6.391586616190171e-06
    description: Joint position resolution, rad per count (2 pi / (8192 * 120), 8192 pulses
      per motor revolution, 120:1 gear).
    read_only: true
    validation:
      gt<>: [0.0]
  position_lower:
    type: double_array
    default_value: [-2.9670597283903604, -2.356194490192345, -2.6179938779914944]
    description: Lower joint limits (inelastic stops), rad; -170, -135, -150 deg.
    read_only: true
    validation:
      size_gt<>: [0]
  position_upper:
    type: double_array
    default_value: [2.9670597283903604, 2.356194490192345, 2.6179938779914944]
    description: Upper joint limits (inelastic stops), rad; 170, 135, 150 deg.
    read_only: true
    additional_constraints: '> position_lower on every joint'
    validation:
      size_gt<>: [0]
  # The actuator (README, The actuator): each option off by default (the rigid joint, an
  # ideal torque source, the exact encoder). RobotParams.validate checks the same rules and
  # the cross-field ones (delay in whole substeps, stiffness on all joints or none, the
  # substep integrating the stiffness, ripple cycles where there is ripple).
  current_loop_bandwidth:
    type: double
    default_value: 0.0
    description: 'Bandwidth of the amplifiers'' current (torque) loop as a first-order lag,
      Hz; 0: an ideal torque source. Servo amplifiers: about 0.5 to 3 kHz (README, The
      actuator).'
    read_only: true
    validation:
      gt_eq<>: [0.0]
  transport_delay:
    type: double
    default_value: 0.0
    description: 'Delay from the command to the amplifier, s (computation, fieldbus,
      amplifier sampling); 0: none. Typically 0 to 2 control periods (0 to 4 ms).'
    read_only: true
    additional_constraints: a whole number of substeps
    validation:
      gt_eq<>: [0.0]
  joint_stiffness:
    type: double_array
    default_value: [0.0]
    description: 'Torsional stiffness of each joint''s transmission, N m/rad; one value for
      every joint, or one per joint. 0 (every joint): rigid joints; > 0 (every joint):
      two-mass joints, the rotor (armature) on the motor side, the links on the link side,
      friction on the motor side. Harmonic drives of this size: about 1e4 to 1e5 N m/rad.'
    read_only: true
    additional_constraints: one value or one per joint; 0 on every joint or > 0 on every
      joint; low enough for the substep (highest two-mass frequency * 2 pi * substep <= 1)
    validation:
      not_empty<>: []
      gt_eq<>: [0.0]
  joint_damping:
    type: double_array
    default_value: [0.0]
    description: Damping of each joint's transmission (in parallel with joint_stiffness), N m
      s/rad; one value for every joint, or one per joint.
    read_only: true
    additional_constraints: one value or one per joint; needs joint_stiffness > 0
    validation:
      not_empty<>: []
      gt_eq<>: [0.0]
  encoder_side:
    type: string
    default_value: motor
    description: 'Side of a compliant joint the encoder measures: motor (the rotor over the
      gear ratio, as on the AT2) or link (the joint''s output). The same for rigid joints.'
    read_only: true
    validation:
      one_of<>: [[motor, link]]
  torque_noise:
    type: double_array
    default_value: [0.0]
    description: Standard deviation of white noise on the motor torque, one sample per
      substep, N m at the joint; one value for every joint, or one per joint.
    read_only: true
    additional_constraints: one value or one per joint
    validation:
      not_empty<>: []
      gt_eq<>: [0.0]
  torque_ripple:
    type: double_array
    default_value: [0.0]
    description: Amplitude A of the torque ripple A sin(c theta) (cogging, commutation),
      theta the rotor angle at the joint's scale, N m at the joint; one value or one per
      joint.
    read_only: true
    additional_constraints: one value or one per joint
    validation:
      not_empty<>: []
      gt_eq<>: [0.0]
  torque_ripple_cycles:
    type: double_array
    default_value: [0.0]
    description: Ripple cycles c per joint revolution (cycles per motor revolution times the
      gear ratio); one value or one per joint.
    read_only: true
    additional_constraints: one value or one per joint; > 0 where torque_ripple is
    validation:
      not_empty<>: []
      gt_eq<>: [0.0]
  encoder_noise:
    type: double
    default_value: 0.0
    description: Standard deviation of the noise added to the encoder's angle before it is
      quantized, rad; 0 none (the AT2's count is 6.39e-6 rad).
    read_only: true
    validation:
      gt_eq<>: [0.0]
  noise_seed:
    type: int
    default_value: 0
    description: Seed of the torque and encoder noise (two streams); a reset restarts them,
      so runs are deterministic.
    read_only: true
    validation:
      gt_eq<>: [0]
  mode:
    type: string
    default_value: lockstep
    description: lockstep (deterministic, as fast as both processes answer) or realtime
      (paced by the wall clock).
    read_only: true
    validation:
      one_of<>: [[lockstep, realtime]]
  rate:
    type: double
    default_value: 500.0
    description: Control rate, Hz; one joint state per period.
    read_only: true
    validation:
      gt<>: [0.0]
  initial_positions:
    type: double_array
    default_value: [0.0, 0.0, 0.0]
    description: Joint positions at start and at a reset without positions, rad.
    read_only: true
    validation:
      size_gt<>: [0]
  m_bar:
    type: double_array
    default_value: [0.789, 0.713, 0.357]
    description: M-bar for the ground-truth stability measure ||I - M^-1 Mbar||, kg m^2.
    read_only: true
    validation:
      size_gt<>: [0]
  command_timeout:
    type: double
    default_value: 0.01
    description: 'realtime: a command older than this, s, means zero torque.'
    read_only: true
  lockstep_resend_timeout:
    type: double
    default_value: 1.0
    description: 'lockstep: re-send the state after this much wall time, s, without a command.'
    read_only: true
  lockstep_first_resend_timeout:
    type: double
    default_value: 1.0
    description: 'lockstep: the same for the first state, before any command has stepped (the
      shorter of the two applies): at start-up the controller''s first command can be lost,
      when its command writer has not yet matched our reader (DDS matches each side on its
      own), and the controller answers a re-sent state with the same command.'
    read_only: true
    validation:
      gt<>: [0.0]
  hold_at_start:
    type: bool
    default_value: true
    description: Hold the arm at rest (brake) until the first command.
    read_only: true
  autostart:
    type: bool
    default_value: true
    description: 'Start at once; false: wait for a call of ~/start (e.g. a recorder that must
      not miss the first state).'
    read_only: true
  executor:
    type: string
    default_value: events
    description: events (rclpy EventsExecutor, the measured fastest) or single_threaded.
    read_only: true
    validation:
      one_of<>: [[events, single_threaded]]
  timing_period:
    type: double
    default_value: 1.0
    description: 'realtime: wall time between ~/timing messages, s (latency, late commands,
      publish intervals).'
    read_only: true
    validation:
      gt<>: [0.0]
  pause_at:
    type: double
    default_value: 0.0
    description: 'lockstep: pause before publishing the first state stamped at or after this
      simulated time, s, until ~/resume; 0: never. May be set while running; an integer is
      taken as seconds.'
    dynamic_typing: true
    additional_constraints: lockstep only; ahead of the simulated time
    validation:
      gt_eq<>: [0.0]
