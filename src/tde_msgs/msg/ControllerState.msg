# Internals of one control step of tde_fuzzy_controller, published on
# /tde_fuzzy_controller/state. Arrays are per joint, in the order of joint_names
# (the controller's `joints` parameter). Angles in rad, torques in N m.

uint8 STATUS_WAITING = 0   # no valid joint state yet: nothing is commanded
uint8 STATUS_RUNNING = 1   # tracking the reference
uint8 STATUS_FAULT = 2     # input rejected or missing: safe torque, see status_reason
uint8 STATUS_HOLDING = 3   # input rejected while running: the last valid torque is sent
                           # again (at most hold_steps in a row, then FAULT); the law did
                           # not step; see status_reason

std_msgs/Header header     # stamp = stamp of the joint state this step answers
string[] joint_names
string law                 # tdc, tde_ivf, tde_tsm, tde_fuzzy, ...
uint8 status
string status_reason

float64[] position_desired      # q_d
float64[] velocity_desired      # dq_d, rad/s
float64[] acceleration_desired  # ddq_d, rad/s^2
float64[] position_measured     # q
float64[] position_error        # e = q_d - q
float64[] velocity_error        # de = dq_d - dq (dq from the position samples)
float64[] sliding_variable      # s of eq. (14), rad/s
float64[] tde_estimate          # TDE part: tau(t-L) - Mbar ddq(t-L)
float64[] injection             # injection part: Mbar (ddq_d + KD de + KP e)
float64[] compensator           # compensator part: Mbar K c(s)
float64[] effort_unsaturated    # sum of the three parts
float64[] effort                # commanded torque after saturation
bool[] saturated                # effort was clipped to effort_limits

float64 sample_interval         # s, from the joint state stamps
float64 compute_time            # s, wall time from receiving the joint state to the command
                                # being ready (input checks, reference, law; no DDS publish)

# Trajectories (reference: hold), from ~/joint_trajectory and the follow_joint_trajectory
# action: counts since start-up, the reason of the last refusal ('' while none), and the
# action goal being executed ('' while none: its UUID in hex).
uint32 trajectories_accepted
uint32 trajectories_rejected
string last_trajectory_error
string active_goal
