# Behaviour measures of one evaluation, as parallel arrays: the raw values, not clipped.
# The search's behaviour space clips them into the run's archive ranges.
string[] names       # e.g. goal_distance [m], human_variation [m], rationality [1], collision [0/1], objects_x_distance [m]
float64[] values     # measure values, same order as names
