# Behaviour measures of one evaluation, as parallel arrays.
string[] names       # e.g. goal_distance [m], human_variation [m], rationality [1], collision [0/1], objects_x_distance [m]
float64[] values     # measure values, clipped into each measure's range
float64[] raw_values # the values before clipping (same order)
bool[] clipped       # true where the raw value was outside the range and was clipped
