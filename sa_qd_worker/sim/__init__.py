"""Layer 2, the simulation: PyBullet arm, simulated human, episode, lockstep pairing. No ROS."""
