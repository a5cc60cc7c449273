# One goal object as the assistance node sees it, robot base frame.
geometry_msgs/Point position          # object (bottle) centre on the table [m]
geometry_msgs/Pose[] target_poses     # end-effector poses that count as reaching this goal [m, unit quaternion]
