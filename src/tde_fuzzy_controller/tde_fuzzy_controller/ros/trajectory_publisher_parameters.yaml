# Parameters of the trajectory_publisher node (generate_parameter_library's format, read by
# tde_ros_utils.parameter_schema), after ros2_controllers_test_nodes' trajectory publisher.
trajectory_publisher:
  controller_name:
    type: string
    default_value: tde_fuzzy_controller
    description: The controller whose joint_trajectory topic
      (/CONTROLLER_NAME/joint_trajectory) is published.
    read_only: true
    validation:
      not_empty<>: []
  joints:
    type: string_array
    default_value: [waist, shoulder, elbow]
    description: Joint names of every trajectory, the order of each goal's positions.
    read_only: true
    validation:
      not_empty<>: []
      unique<>: []
  goal_names:
    type: string_array
    default_value: []
    description: 'The goals, visited in this order, in a loop: each names a parameter
      goals.NAME with one position per joint, rad. Required: the default, none, is
      refused at start-up.'
    read_only: true
    validation:
      unique<>: []
  goals:
    __map_goal_names:
      type: double_array
      description: 'Goal named in goal_names: one position per joint, rad (within the
        controller''s position_lower/upper).'
      read_only: true
      validation:
        tde_ros_utils::same_size_as: [joints]
  time_from_start:
    type: double
    default_value: 3.0
    description: Duration of each move, s (the point's time_from_start); the controller
      interpolates from its current desired state.
    read_only: true
    validation:
      gt<>: [0.0]
  wait_sec_between_publish:
    type: double
    default_value: 5.0
    description: 'Period of publication, s of the node''s clock (simulated time with
      use_sim_time): at least time_from_start, so that each move ends before the next.'
    read_only: true
    validation:
      gt<>: [0.0]
  loops:
    type: int
    default_value: 0
    description: How many times the goals are visited; 0 = for ever. The node exits after
      the last publication plus time_from_start.
    read_only: true
    validation:
      gt_eq<>: [0]
