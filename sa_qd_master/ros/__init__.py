"""ROS shell of the master: the dispatcher that sends scenarios to the workers."""
