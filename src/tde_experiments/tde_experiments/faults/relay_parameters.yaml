# Parameters of the fault_relay node, in generate_parameter_library's format, read by
# tde_ros_utils.parameter_schema: declaration, validation, `ros2 param describe` and the
# README table come from here. All are read at start-up; dynamic typing lets an integer
# stand for seconds or a fraction (delay_spike_period:=1). The cross-field rule (a spike
# shorter than its period) is FaultConfig.validate's.
fault_relay:
  drop_fraction:
    type: double
    default_value: 0.0
    description: Fraction of the states not delivered to the controller; the relay answers a
      dropped state with the last forwarded command (zero-order hold). Never before the
      first command.
    read_only: true
    dynamic_typing: true
    validation:
      bounds<>: [0.0, 1.0]
  seed:
    type: int
    default_value: 0
    description: Seed of the random drops and of the encoder noise.
    read_only: true
    dynamic_typing: true
  delay_spike_period:
    type: double
    default_value: 0.0
    description: 'Delay spikes start every this many s of simulated time (first at t =
      period); 0: no spikes.'
    read_only: true
    dynamic_typing: true
    validation:
      gt_eq<>: [0.0]
  delay_spike_duration:
    type: double
    default_value: 0.0
    description: 'Length of each delay spike, s of simulated time: its states are held back,
      answered with the last forwarded command, then delivered in order in a burst before
      the next delivered state; 0: no spikes.'
    read_only: true
    dynamic_typing: true
    additional_constraints: < delay_spike_period
    validation:
      gt_eq<>: [0.0]
  encoder_noise_std:
    type: double
    default_value: 0.0
    description: 'Standard deviation of the Gaussian noise added to the positions delivered to
      the controller, rad; 0: none.'
    read_only: true
    dynamic_typing: true
    validation:
      gt_eq<>: [0.0]
  disturbance_start:
    type: double
    default_value: 0.0
    description: Start of the torque disturbance, s of simulated time.
    read_only: true
    dynamic_typing: true
    validation:
      gt_eq<>: [0.0]
  disturbance_duration:
    type: double
    default_value: 0.0
    description: 'Length of the torque disturbance, s of simulated time; 0: none.'
    read_only: true
    dynamic_typing: true
    validation:
      gt_eq<>: [0.0]
  disturbance_torque:
    type: double_array
    default_value: [0.0, 0.0, 0.0]
    description: 'Torque added to each command sent to the simulator during the disturbance,
      N m per joint (at the actuator input: clipped with the command to the torque limits by
      the simulator).'
    read_only: true
    dynamic_typing: true
    validation:
      not_empty<>: []
  executor:
    type: string
    default_value: events
    description: events (rclpy EventsExecutor) or single_threaded.
    read_only: true
    dynamic_typing: true
    validation:
      one_of<>: [[events, single_threaded]]
