"""Layer 3, search: behaviour spaces, archives, the algorithms and their registry. No ROS."""
