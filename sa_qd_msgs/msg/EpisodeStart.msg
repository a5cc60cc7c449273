# Start of an episode, published latched (transient local) by the arm node before tick 0.
# The simulated human (human node) resets on it and answers with an EpisodeAck.
std_msgs/Header header     # stamp: sim time of tick 0 (always 0); frame_id: base frame name
uint64 episode             # same counter as Scene.episode
Scenario scenario          # the scenario (paper frame) the simulated human follows
float64 rate_hz            # control rate [Hz]
bool lockstep              # true: one tick per assistance command (search); false: wall-clock pace (live)
string advance_rule         # the simulated user's waypoint-advance rule (reference-near | reference | proximity)
