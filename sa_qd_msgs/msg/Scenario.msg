# One shared-autonomy scenario, in the paper's table frame (metres).
# x is lateral in [0, 0.25], y is depth (away from the robot) in [0, 0.2].
float64[] goal_x        # lateral goal positions [m], one per goal (1..3 goals)
float64[] goal_y        # depth goal positions [m], same length as goal_x
uint32 human_goal       # index into goal_x / goal_y of the goal the (simulated) human wants
float64[] disturbances  # lateral shifts of the 5 intermediate human waypoints [m], each in [-0.05, 0.05]
Obstacle obstacle       # optional sphere (obstacle.present = false when absent)
