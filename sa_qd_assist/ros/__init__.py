"""ROS shell of the assistance: the assistance node, message conversions, QoS and node helpers."""
