# The result of one evaluation; also stored as the last message of every bag.
string run_id              # search run the evaluation belongs to
uint64 evaluation_id       # evaluation id within the run
bool ok                    # false: refused or failed, see error
string error               # reason when not ok (e.g. "scenario.goal_x[1]: 0.31 outside [0, 0.25]"); empty when ok
float64 assessment         # time to completion [s], capped at the time limit (10 s; 15 s with an obstacle)
Measures measures          # behaviour measures (raw values)
bool reached               # the end effector reached the human's goal
bool collided              # the end effector / arm touched the obstacle
uint32 ticks               # control ticks simulated
string outcome             # reached | collision | timeout | timeout-wrong-goal | timeout-stall | timeout-deadlock
float64[] final_belief     # assistance belief over goals at the end of the episode
string bag_path            # rosbag2 folder (MCAP storage) of this evaluation; empty when not recorded
string worker_id           # id of the worker that ran it
float64 wall_time          # worker wall-clock time for the request [s]
string policy              # assistance policy that ran (ho | ho-nolinear | blend-timid | blend-aggressive | external)
string sim                 # kinematic | dynamic
float64 rate_hz            # control rate [Hz]
string advance_rule        # the simulated user's waypoint-advance rule that ran
SteppingRecord stepping    # how the assistance node's commands met the ticks (empty when refused)
