# Optional spherical obstacle, paper table frame.
bool present      # false: the scenario has no obstacle; the other fields are then 0
float64 x         # lateral position of the sphere centre [m]
float64 y         # depth position of the sphere centre [m]
float64 radius    # sphere radius [m], in (0, 0.1]
