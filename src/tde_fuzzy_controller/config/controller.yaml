# Parameters of the tde_fuzzy_controller node (ros2 run tde_fuzzy_controller controller
# --ros-args --params-file config/controller.yaml). Values are the paper's (section 3).
# All but `joints` can be changed while running with `ros2 param set`; a rejected value
# leaves the running controller untouched and the reason is returned.
tde_fuzzy_controller:
  ros__parameters:
    # Order of every per-joint array below and of /effort_controller/commands.
    joints: [waist, shoulder, elbow]
    # Control law: tdc (Hsia's TDC, eq. 9), tde_ivf (eq. 22), tde_tsm (eq. 23) or
    # tde_fuzzy (the paper's TDE-Fuzzy, eq. 17).
    law: tdc
    # Desired error dynamics e'' + KD e' + KP e = 0, per joint (1/s^2, 1/s).
    kp: [100.0, 100.0, 100.0]
    kd: [20.0, 20.0, 20.0]
    # Constant inertia estimate M-bar, diagonal, kg m^2.
    m_bar: [0.789, 0.713, 0.357]
    # Symmetric torque limits, N m (the AT2's continuous motor torque x 120).
    effort_limits: [76.0, 76.0, 38.0]
    # Compensator Mbar K c(s) on the integral sliding variable s: K per joint (1/s), the
    # paper's for TDE-IVF and TDE-TSM and, for a like-for-like comparison, TDE-Fuzzy too.
    k: [10.0, 15.0, 20.0]
    # TDE-TSM's exponent: c(s) = |s|^gamma sgn(s).
    gamma: [0.4, 0.4, 0.4]
    # After a change of law or compensator parameters the compensator torque is
    # cross-faded over this time, s (bumpless switching; 0 = at once).
    law_switch_time: 0.05
    # L = 1 / control_rate; a faster /joint_states stream is decimated to it.
    control_rate: 500.0
    # Seed of tau(t-L) at every (re-)activation: joint_state (the reported effort; if absent
    # or not finite, the last published torque) or zero.
    initial_effort: joint_state
    # TDE laws: conditional integration of e in s while a joint is saturated (anti-windup).
    anti_windup: true
    # TDE laws, while a joint's reference is at rest: the quiet hold (an error within
    # deadband, rad, counts as zero in s; integral(e) and the anchors of s fade with
    # fade_time, s; s stays continuous). A joint with a compensator stuck outside the band
    # for stuck_time s is pulled once per rest: its compensator torque toward the target
    # rises at least at pull_rate x effort_limits per second until it breaks loose, adding
    # at most pull_limit x effort_limits (pull_rate 0: off). false: the paper's law at rest.
    rest:
      quiet: true
      deadband: [9.6e-06, 9.6e-06, 9.6e-06]
      fade_time: 0.01
      pull_rate: 0.5
      pull_limit: 0.3
      stuck_time: 0.02
    # Input checks. A joint state is rejected if a joint moved more than
    # max_joint_velocity * dt + 2 position_tolerance since the last valid one (rad/s per
    # joint; rad: allowance for noise and quantization of one sample), besides non-finite
    # positions, wrong lengths, missing or duplicate names and stamps going backwards.
    max_joint_velocity: [6.0, 6.0, 6.0]
    position_tolerance: 0.001
    # A rejected state is answered by holding the last valid torque, at most hold_steps in a
    # row (5 = 10 ms at 500 Hz); then FAULT: fault_effort (zero, or hold the last valid
    # torque) is published, status FAULT with the reason on ~/state, the reason logged.
    hold_steps: 5
    fault_effort: zero
    # Leave FAULT after recovery_samples valid, mutually consistent states (re-activation:
    # law reset, reference restarted from the current position); with auto_recover false
    # only the ~/reset service (std_srvs/Trigger) re-arms.
    auto_recover: true
    recovery_samples: 3
    # Watchdog: no valid state for state_timeout s of wall time means FAULT, the safe torque
    # is repeated at 100 Hz meanwhile; a stamp gap longer than this is an outage (FAULT).
    state_timeout: 0.1
    # Executor of the control thread: events (rclpy EventsExecutor, measured fastest) or
    # single_threaded. Read at start-up.
    executor: events
    fis_build_process: true   # a changed FIS is built in a helper process
    # The reference: hold (the position at activation, until a trajectory arrives on
    # ~/joint_trajectory) or paper_protocol (the built-in test below; the experiment, demo
    # and sim_demo.launch.py choose it).
    reference: hold
    # Joint limits a trajectory must stay inside (the AT2's, as in simulator.yaml).
    position_lower: [-2.9670597283903604, -2.356194490192345, -2.6179938779914944]
    position_upper: [2.9670597283903604, 2.356194490192345, 2.6179938779914944]
    # Built-in reference: every joint goes out to each displacement and back, each move a
    # quintic of move_duration s, starting from the position at activation.
    # max_start_age: a trajectory stamped longer ago than this, s, is refused.
    trajectory:
      targets_deg: [30.0, 45.0]
      move_duration: 5.0
      max_start_age: 1.0
    # ~/follow_joint_trajectory (JTC's constraints.*, per joint in the order of joints):
    # path (trajectory) and goal tolerances, rad, 0 = not checked; the default goal velocity
    # tolerance, rad/s; goal_time, s, 0 = wait for ever. A goal's own tolerances win.
    constraints:
      trajectory: [0.0, 0.0, 0.0]
      goal: [0.0, 0.0, 0.0]
      stopped_velocity_tolerance: 0.01
      goal_time: 0.0
    # The action's type: auto (control_msgs where installed, else tde_msgs), control_msgs or
    # tde_msgs; its feedback rate, Hz. Read at start-up / at run time.
    action_type: auto
    action_monitor_rate: 20.0
    # The Mamdani FIS of TDE-Fuzzy: the paper's section 2.2 exactly. A set is 3 points
    # (triangle a, b, c) or 4 (trapezoid a, b, c, d); the set names and their number are
    # fixed at start-up. fis.file: a MATLAB .fis file that replaces all of this.
    fis:
      file: ''
      input_sets: [NB, NM, NS, Zero, PS, PM, PB]
      output_sets: [NB, NM, NS, Zero, PS, PM, PB]
      input:
        NB: [-1.5, -1.0, -0.6, -0.3]
        NM: [-0.65, -0.23, -0.11]
        NS: [-0.285, -0.1, 0.0]
        Zero: [-0.1, 0.0, 0.1]
        PS: [0.0, 0.1, 0.285]
        PM: [0.11, 0.23, 0.65]
        PB: [0.3, 0.6, 1.0, 1.5]
      output:
        NB: [-1.5, -1.0, -0.9, -0.6]
        NM: [-0.8, -0.6, -0.3]
        NS: [-0.6, -0.3, -0.05]
        Zero: [-0.1, 0.0, 0.1]
        PS: [0.05, 0.3, 0.6]
        PM: [0.3, 0.6, 0.8]
        PB: [0.6, 0.9, 1.0, 1.5]
      # If input is X then output is X, for each set.
      rules: ['Zero:Zero', 'NB:NB', 'NM:NM', 'NS:NS', 'PB:PB', 'PM:PM', 'PS:PS']
      input_range: [-1.0, 1.0]
      output_range: [-1.0, 1.0]
      # s (rad/s) is divided by input_scale, then clipped to input_range.
      input_scale: 1.0
      # centroid: exact over the continuous output range; centroid_101: MATLAB evalfis.
      defuzzifier: centroid
      allow_unstable: false
    # BASELINES (law: pid or ctc), not model-free. pid: what ros2_control's
    # joint_trajectory_controller does with an effort interface, gains tuned on the
    # simulated AT2 (benchmarks/baseline_tuning.py); the integrator is seeded with the
    # reported holding effort. ctc: computed torque with the URDF's rigid-body model, the
    # payload and rotor inertia it assumes, and no friction model; kp, kd as above. The
    # model is handed in by name (this package imports no simulator): the simulated arm's
    # is tde_experiments.arm_model:pybullet_arm_model, which the experiment tools set.
    pid:
      p: [11110.7, 10432.3, 3909.2]
      i: [444428.8, 417292.8, 175913.8]
      d: [194.44, 260.81, 86.87]
      i_clamp: [38.0, 38.0, 19.0]
      ff_velocity_scale: [0.0, 0.0, 0.0]
    ctc:
      payload_mass: 3.0
      armature: [0.5, 0.5, 0.25]
      robot: at2
      model: ''
