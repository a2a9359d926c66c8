# The paper's comparison on the simulated AT2 (ros2 run tde_experiments experiment).
# Every run: simulator and controller as separate processes in lockstep, recorded as a
# rosbag2 (mcap). Command-line options override: --laws, --scenarios, --duration, --set.
duration: 20.0          # s of simulated time per run: the paper's 20 s protocol
# The four laws of the paper, then the two baselines (clearly not model-free).
laws: [tdc, tde_ivf, tde_tsm, tde_fuzzy, pid, ctc]
# Controller parameters for every run (on top of config/controller.yaml); gains here are
# the paper's: kp 100, kd 20, K = diag(10, 15, 20), gamma 0.4, M-bar diag(.789, .713, .357).
controller: {}
# Simulator parameters per scenario (on top of config/simulator.yaml).
scenarios:
  default:              # 3 kg payload, Coulomb friction and stiction on: the paper's case
    payload_mass: 3.0
    friction_enabled: true
  friction_off:         # only viscous friction: where the TDE error comes from
    payload_mass: 3.0
    friction_enabled: false
  payload_0:            # no payload: a load the computed-torque model does not know
    payload_mass: 0.0
    friction_enabled: true
topics:                 # what each bag records
  - [joint_states, sensor_msgs/msg/JointState]
  - [effort_controller/commands, std_msgs/msg/Float64MultiArray]
  - [/tde_fuzzy_controller/state, tde_msgs/msg/ControllerState]
  - [/puma_sim/ground_truth, tde_msgs/msg/GroundTruth]
  - [/clock, rosgraph_msgs/msg/Clock]
