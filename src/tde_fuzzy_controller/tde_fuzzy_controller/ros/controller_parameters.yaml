# Parameters of the tde_fuzzy_controller node, in generate_parameter_library's format,
# read by tde_ros_utils.parameter_schema: declaration, validation, `ros2 param describe`
# and the README table come from here. Defaults equal the core's dataclass defaults
# (test_parameter_schema.py). Cross-field rules (the FIS's order and stability, a ctc model
# when law is ctc) stay in the core's validate().
tde_fuzzy_controller:
  joints:
    type: string_array
    default_value: [waist, shoulder, elbow]
    description: Joint names, the order of every per-joint parameter and of the published
      efforts.
    read_only: true
    additional_constraints: names non-empty
    validation:
      not_empty<>: []
      unique<>: []
  reference:
    type: string
    default_value: hold
    description: 'Source of the reference, from the next activation on: hold (hold the
      position measured at activation until a trajectory arrives on ~/joint_trajectory, and
      the last point after one ends) or paper_protocol (the built-in test of trajectory.*:
      0 -> 30 deg -> 0, 0 -> 45 deg -> 0 from the activation position).'
    validation:
      one_of<>: [[hold, paper_protocol]]
  position_lower:
    type: double_array
    default_value: [-2.9670597283903604, -2.356194490192345, -2.6179938779914944]
    description: Lower joint limits, rad, per joint; a trajectory point below is refused
      (default the AT2's -170 / -135 / -150 deg).
    validation:
      tde_ros_utils::same_size_as: [joints]
  position_upper:
    type: double_array
    default_value: [2.9670597283903604, 2.356194490192345, 2.6179938779914944]
    description: Upper joint limits, rad, per joint; a trajectory point above is refused.
    validation:
      tde_ros_utils::same_size_as: [joints]
  law:
    type: string
    default_value: tdc
    description: Control law; pid and ctc are baselines, not model-free.
    validation:
      one_of<>: [[tdc, tde_ivf, tde_tsm, tde_fuzzy, pid, ctc]]
  kp:
    type: double_array
    default_value: [100.0, 100.0, 100.0]
    description: KP of the desired error dynamics e'' + KD e' + KP e = 0, 1/s^2, per joint.
    validation:
      gt_eq<>: [0.0]
      tde_ros_utils::same_size_as: [joints]
  kd:
    type: double_array
    default_value: [20.0, 20.0, 20.0]
    description: KD of the desired error dynamics, 1/s, per joint.
    validation:
      gt_eq<>: [0.0]
      tde_ros_utils::same_size_as: [joints]
  m_bar:
    type: double_array
    default_value: [0.789, 0.713, 0.357]
    description: Diagonal of the constant inertia estimate M-bar, kg m^2.
    validation:
      gt<>: [0.0]
      tde_ros_utils::same_size_as: [joints]
  effort_limits:
    type: double_array
    default_value: [76.0, 76.0, 38.0]
    description: Symmetric torque limits, N m; every published effort is clipped to them.
    validation:
      gt<>: [0.0]
      tde_ros_utils::same_size_as: [joints]
  k:
    type: double_array
    default_value: [10.0, 15.0, 20.0]
    description: Compensator gain K, 1/s, per joint; the torque term is Mbar K c(s) (TDE-IVF,
      TDE-TSM and TDE-Fuzzy).
    validation:
      gt_eq<>: [0.0]
      tde_ros_utils::same_size_as: [joints]
  gamma:
    type: double_array
    default_value: [0.4, 0.4, 0.4]
    description: 'TDE-TSM exponent: c(s) = |s|^gamma sgn(s).'
    validation:
      gt<>: [0.0]
      lt_eq<>: [1.0]
      tde_ros_utils::same_size_as: [joints]
  law_switch_time:
    type: double
    default_value: 0.05
    description: Cross-fade time of the compensator torque after a change of law or
      compensator parameters, s (0 = at once).
    validation:
      gt_eq<>: [0.0]
  control_rate:
    type: double
    default_value: 500.0
    description: Control rate, Hz (L = 1/rate); a faster joint state stream is decimated.
    validation:
      gt<>: [0.0]
  initial_effort:
    type: string
    default_value: joint_state
    description: 'Seed of tau(t-L) at every (re-)activation: joint_state (the effort the robot
      reports, so the arm does not sag; if absent or not finite, the last published torque)
      or zero.'
    validation:
      one_of<>: [[joint_state, zero]]
  anti_windup:
    type: bool
    default_value: true
    description: 'TDE laws: conditional integration of e in s while saturated (e is not
      integrated on a joint whose last torque was clipped when that pushes further into
      saturation); false: plain integration.'
  rest:
    quiet:
      type: bool
      default_value: true
      description: 'TDE laws, per joint while its reference is at rest (desired velocity and
        acceleration exactly zero): shape s so that the hold is quiet, the stick-slip limit
        cycle of the integral sliding action against stiction removed. An error within
        rest.deadband counts as zero in s, integral(e) and the anchors of s fade with
        rest.fade_time, and s is re-anchored where the rest begins or ends, so it stays
        continuous; inside the band the law is TDC. false: the paper''s law at rest too (the
        experiment harness and sim_demo.launch.py set it for reference paper_protocol).'
    deadband:
      type: double_array
      default_value: [9.6e-06, 9.6e-06, 9.6e-06]
      description: 'Quiet hold: half-width of the dead zone on e at rest, rad, per joint; an
        error beyond it enters s whole. Default 1.5 counts of the AT2 encoder (6.39e-6 rad):
        the target lies between two counts, and a measured error within 1.5 counts is a true
        error of at most 2.'
      validation:
        gt_eq<>: [0.0]
        tde_ros_utils::same_size_as: [joints]
    fade_time:
      type: double
      default_value: 0.01
      description: 'Quiet hold: time constant of the fading of integral(e) and of the anchors
        of s at rest, s. A few control periods: s has no step, yet TDE-TSM, whose c(s) is
        steepest at s = 0, adds little torque while it fades (4 to 15 ms measured quiet;
        from 20 ms TDE-TSM hunts again).'
      validation:
        gt<>: [0.0]
    pull_rate:
      type: double
      default_value: 0.5
      description: 'Quiet hold, breakaway pull, 1/s: while a joint with a compensator (not
        TDC) is stuck outside rest.deadband at rest, its compensator torque toward the
        target rises at least at pull_rate x effort_limits per second, until it breaks
        loose; then not again until its rest ends (a joint left stuck past the target must
        have its torque carried across the whole stiction band, slowly by a linear c(s)).
        0: off. 0.5: 20 % of the limit in 0.4 s (the AT2''s stiction band); 0.4 measured too
        slow for the hold 0.5 s after a move, 0.5 within 2 counts on four of five moves.'
      validation:
        gt_eq<>: [0.0]
    pull_limit:
      type: double
      default_value: 0.3
      description: 'Quiet hold, breakaway pull: the most torque it adds in one rest, as a
        fraction of effort_limits (measured need on the AT2: at most 0.19).'
      validation:
        gt_eq<>: [0.0]
    stuck_time:
      type: double
      default_value: 0.02
      description: 'Quiet hold, breakaway pull: how long, s, a joint at rest must read the
        same position before it counts as stuck (shorter: a joint still settling is pushed
        past the target; 20 and 50 ms measured).'
      validation:
        gt_eq<>: [0.0]
  max_joint_velocity:
    type: double_array
    default_value: [6.0, 6.0, 6.0]
    description: 'Input check: fastest speed the arm can physically reach, rad/s, per joint. A
      joint state whose position moved more than max_joint_velocity * dt + 2
      position_tolerance from the last valid one is rejected.'
    validation:
      gt<>: [0.0]
      tde_ros_utils::same_size_as: [joints]
  position_tolerance:
    type: double
    default_value: 0.001
    description: 'Input check: allowance for noise and quantization of one position sample,
      rad, in the jump bound (the AT2 encoder count is 6.4e-6 rad).'
    validation:
      gt_eq<>: [0.0]
  hold_steps:
    type: int
    default_value: 5
    description: 'A rejected joint state is answered by holding the last valid torque, for at
      most this many in a row; the next one enters FAULT (0: FAULT at once). 5 = 10 ms at
      500 Hz.'
    validation:
      gt_eq<>: [0]
  fault_effort:
    type: string
    default_value: zero
    description: 'Torque published in FAULT: zero, or hold (the last valid torque). Logged, and
      status FAULT with the reason in ~/state.'
    validation:
      one_of<>: [[zero, hold]]
  auto_recover:
    type: bool
    default_value: true
    description: 'Leave FAULT by itself after recovery_samples consistent joint states (then
      re-activation: law reset, reference restarted from the current position); false: only
      the ~/reset service re-arms.'
  recovery_samples:
    type: int
    default_value: 3
    description: Valid joint states in a row, each within the position-jump bound of the
      previous one, that end a FAULT (auto_recover).
    validation:
      gt_eq<>: [1]
  state_timeout:
    type: double
    default_value: 0.1
    description: 'Watchdog: no valid joint state for this long (s of steady wall time) while
      active means FAULT, the safe torque repeated at 100 Hz; a stamp gap longer than this is
      an outage (FAULT, then recovery). The launch file and the test harness set 5 s in
      lockstep, where a pause of the simulator is no hazard.'
    validation:
      gt<>: [0.0]
  executor:
    type: string
    default_value: events
    description: 'Executor of the control thread: events (rclpy EventsExecutor, the measured
      fastest) or single_threaded.'
    read_only: true
    validation:
      one_of<>: [[events, single_threaded]]
  fis_build_process:
    type: bool
    default_value: true
    description: 'Build the table of a changed FIS (5-20 ms of Python) in a helper process,
      so that the parameter thread does not hold the interpreter the control thread needs;
      the helper starts at the first change, which waits for it (~0.2 s); false: in the
      parameter thread.'
    read_only: true
  pid:
    p:
      type: double_array
      default_value: [11110.7, 10432.3, 3909.2]
      description: 'BASELINE pid: proportional gain, N m/rad, per joint (tuned on the
        simulated AT2).'
      validation:
        gt_eq<>: [0.0]
        tde_ros_utils::same_size_as: [joints]
    i:
      type: double_array
      default_value: [444428.8, 417292.8, 175913.8]
      description: 'BASELINE pid: integral gain, N m/(rad s), per joint.'
      validation:
        gt_eq<>: [0.0]
        tde_ros_utils::same_size_as: [joints]
    d:
      type: double_array
      default_value: [194.44, 260.81, 86.87]
      description: 'BASELINE pid: derivative gain, N m s/rad, per joint.'
      validation:
        gt_eq<>: [0.0]
        tde_ros_utils::same_size_as: [joints]
    i_clamp:
      type: double_array
      default_value: [38.0, 38.0, 19.0]
      description: 'BASELINE pid: bound of the integral term, N m, per joint.'
      validation:
        gt_eq<>: [0.0]
        tde_ros_utils::same_size_as: [joints]
    ff_velocity_scale:
      type: double_array
      default_value: [0.0, 0.0, 0.0]
      description: 'BASELINE pid: velocity feed-forward, N m s/rad, per joint.'
      validation:
        gt_eq<>: [0.0]
        tde_ros_utils::same_size_as: [joints]
  ctc:
    payload_mass:
      type: double
      default_value: 3.0
      description: 'BASELINE ctc: payload the model assumes, kg.'
      validation:
        gt_eq<>: [0.0]
    armature:
      type: double_array
      default_value: [0.5, 0.5, 0.25]
      description: 'BASELINE ctc: rotor inertia the model assumes, kg m^2, per joint
        (datasheet).'
      validation:
        gt_eq<>: [0.0]
        tde_ros_utils::same_size_as: [joints]
    robot:
      type: string
      default_value: at2
      description: 'BASELINE ctc: the arm the model factory builds (for the simulated arms: a
        simulator preset at2, kuka_iiwa or panda, a robot YAML or a URDF).'
      validation:
        not_empty<>: []
    model:
      type: string
      default_value: ''
      description: "BASELINE ctc: the arm model's factory, 'module:function' (the simulated
        arm: tde_experiments.arm_model:pybullet_arm_model)."
      additional_constraints: "'module:function' or empty; needed when law is ctc"
  trajectory:
    targets_deg:
      type: double_array
      default_value: [30.0, 45.0]
      description: 'Built-in reference: displacements, deg, each visited out and back from the
        activation position.'
      validation:
        not_empty<>: []
    move_duration:
      type: double
      default_value: 5.0
      description: 'Built-in reference: duration of each quintic move, s.'
      validation:
        gt<>: [0.0]
    max_start_age:
      type: double
      default_value: 1.0
      description: A trajectory whose header stamp is older than this, s, is refused (a
        zero stamp means now).
      validation:
        gt_eq<>: [0.0]
  # Execution monitoring of follow_joint_trajectory goals, as joint_trajectory_controller's
  # constraints.* (which it sets per joint by name; here per joint in the order of joints).
  constraints:
    trajectory:
      type: double_array
      default_value: [0.0, 0.0, 0.0]
      description: 'Path tolerance per joint, rad: while a goal''s trajectory runs, |q_d -
        q| beyond it aborts the goal (PATH_TOLERANCE_VIOLATED) and the arm holds the measured
        position; 0 = not checked. A goal''s path_tolerance entries override it.'
      validation:
        tde_ros_utils::same_size_as: [joints]
        lower_element_bounds<>: [0.0]
    goal:
      type: double_array
      default_value: [0.0, 0.0, 0.0]
      description: 'Goal tolerance per joint, rad: after the trajectory''s end the goal
        succeeds once every |q_last - q| is within it (and every speed within
        stopped_velocity_tolerance); 0 = not checked. A goal''s goal_tolerance overrides it.'
      validation:
        tde_ros_utils::same_size_as: [joints]
        lower_element_bounds<>: [0.0]
    stopped_velocity_tolerance:
      type: double
      default_value: 0.01
      description: 'Default goal velocity tolerance, rad/s, of every joint (|dq_d - dq| with
        dq from the position samples); 0 = not checked.'
      validation:
        gt_eq<>: [0.0]
    goal_time:
      type: double
      default_value: 0.0
      description: 'How long after the trajectory''s end the goal tolerance may still be
        reached, s, before the goal aborts (GOAL_TOLERANCE_VIOLATED); 0 = wait for ever. A
        goal''s non-zero goal_time_tolerance overrides it.'
      validation:
        gt_eq<>: [0.0]
  action_type:
    type: string
    default_value: auto
    description: 'Type of ~/follow_joint_trajectory: control_msgs (control_msgs/action/
      FollowJointTrajectory, what MoveIt sends), tde_msgs (its field-for-field mirror), or
      auto: control_msgs where it can be imported, else tde_msgs.'
    read_only: true
    validation:
      one_of<>: [[auto, control_msgs, tde_msgs]]
  action_monitor_rate:
    type: double
    default_value: 20.0
    description: 'Rate of the action''s feedback, Hz of the joint states'' time (a goal''s
      tolerances are checked at every control step).'
    validation:
      gt<>: [0.0]
  # The Mamdani FIS of TDE-Fuzzy; defaults are the paper's (FisConfig.paper()). Set order,
  # breakpoint order, rules naming existing sets and the stability condition are checked
  # when the FIS is built (fuzzy/fis.py).
  fis:
    file:
      type: string
      default_value: ''
      description: 'MATLAB .fis file to load into the fis.* parameters (at start-up, or later
        with the same set names); empty: the parameters as given. A file given at start-up
        wins over the fis.* values of the params YAML.'
    input_sets:
      type: string_array
      default_value: [NB, NM, NS, Zero, PS, PM, PB]
      description: Names of the input fuzzy sets, in order (fixed at start-up).
      read_only: true
      validation:
        not_empty<>: []
        unique<>: []
    output_sets:
      type: string_array
      default_value: [NB, NM, NS, Zero, PS, PM, PB]
      description: Names of the output fuzzy sets, in order (fixed at start-up).
      read_only: true
      validation:
        not_empty<>: []
        unique<>: []
    input:
      __map_fis.input_sets:
        type: double_array
        description: 'Input set named in fis.input_sets: 3 points (triangle a, b, c) or 4
          (trapezoid a, b, c, d), on the input universe.'
        additional_constraints: points in non-decreasing order
        validation:
          size_gt<>: [2]
          size_lt<>: [5]
    output:
      __map_fis.output_sets:
        type: double_array
        description: 'Output set named in fis.output_sets: 3 points (triangle a, b, c) or 4
          (trapezoid a, b, c, d), on the output universe.'
        additional_constraints: points in non-decreasing order
        validation:
          size_gt<>: [2]
          size_lt<>: [5]
    rules:
      type: string_array
      default_value: ['Zero:Zero', 'NB:NB', 'NM:NM', 'NS:NS', 'PB:PB', 'PM:PM', 'PS:PS']
      description: Rules 'INPUT_SET:OUTPUT_SET' (if input is INPUT_SET then output is
        OUTPUT_SET), one per input set at most.
      additional_constraints: sets that exist
    input_range:
      type: double_array
      default_value: [-1.0, 1.0]
      description: Input universe [lo, hi]; s / input_scale is clipped to it.
      additional_constraints: lo < hi
      validation:
        fixed_size<>: [2]
    output_range:
      type: double_array
      default_value: [-1.0, 1.0]
      description: Output universe [lo, hi] of the centroid.
      additional_constraints: lo < hi
      validation:
        fixed_size<>: [2]
    input_scale:
      type: double
      default_value: 1.0
      description: s is divided by this before the FIS, rad/s.
      validation:
        gt<>: [0.0]
    defuzzifier:
      type: string
      default_value: centroid
      description: "centroid (exact over the continuous output range) or centroid_101 (MATLAB
        evalfis' 101-point sum)."
      validation:
        one_of<>: [[centroid, centroid_101]]
    allow_unstable:
      type: bool
      default_value: false
      description: Accept a FIS that violates x fuzzy(x) > 0 (the condition of the paper's
        stability argument).
