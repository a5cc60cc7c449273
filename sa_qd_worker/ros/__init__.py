"""ROS shell of the worker: arm / human / joystick nodes, the worker service, bags, client."""
