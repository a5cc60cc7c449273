# The assistance node's belief over goals, published every control tick (for logging).
std_msgs/Header header     # stamp: sim time of the tick the belief was computed for (= that tick's ee_pose stamp)
uint64 episode             # Scene.episode this belief belongs to; the first Belief of an episode is the ready signal
float64[] probabilities    # P(goal i), same order as Scene.goals, sums to 1
float64 confidence         # top probability minus the second one (1 with a single goal)
float64 blend_alpha        # blending arbitration in [0, 1]; NaN for hindsight optimization
