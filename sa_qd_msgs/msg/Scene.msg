# What the assistance node needs to know about the world, robot base frame.
# Published latched (transient local) by the arm node at the start of every episode.
std_msgs/Header header                # stamp: sim time of the episode start; frame_id: base frame name
uint64 episode                        # episode counter of the arm node (changes at every reset)
float64 dt                            # control period [s] (1 / rate_hz): the dt passed to the policy
Goal[] goals                          # candidate goals, in the scenario's goal order
bool has_obstacle                     # true when obstacle_center / obstacle_radius are meaningful
geometry_msgs/Point obstacle_center   # sphere centre [m]
float64 obstacle_radius               # sphere radius [m]
