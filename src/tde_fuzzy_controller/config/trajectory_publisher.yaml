# trajectory_publisher: waypoints for tde_fuzzy_controller (reference: hold), one move each
# wait_sec_between_publish s, in a loop. Run with
#   ros2 run tde_fuzzy_controller trajectory_publisher --ros-args \
#     --params-file install/tde_fuzzy_controller/share/tde_fuzzy_controller/config/trajectory_publisher.yaml
trajectory_publisher:
  ros__parameters:
    controller_name: tde_fuzzy_controller
    joints: [waist, shoulder, elbow]
    goal_names: [reach, fold, home]
    goals:
      reach: [0.5, 0.8, -0.2]
      fold: [-0.3, 0.4, 0.6]
      home: [0.0, 0.0, 0.0]
    time_from_start: 3.0
    wait_sec_between_publish: 5.0
    loops: 0
