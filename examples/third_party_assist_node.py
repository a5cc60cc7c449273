#!/usr/bin/env python3
"""A shared-autonomy assistance node as a lab would write it: plain rclpy, standard messages,
a timer, no sa-qd import. sa-qd tests it unmodified (docs/topics.md, "Plugging in your own
node (standard messages)").

Every control period it blends the user's twist with a twist towards the grasp target
nearest to the end effector ("move to the nearest goal"), more so the closer the target:

    alpha = max_alpha * clip((far - d) / (far - near), 0, 1)      d: distance to that target [m]
    cmd   = (1 - alpha) * user + alpha * gain * (target - ee)      (speed capped at max_speed)

Topics (relative; remap them to your robot's):
    teleop/cmd_vel  geometry_msgs/Twist (TwistStamped with user_stamped:=true)   the user's command
    ee_pose         geometry_msgs/PoseStamped                                    end-effector pose
    goals           geometry_msgs/PoseArray (transient local)                    one grasp target per goal
    assist/cmd_vel  geometry_msgs/Twist (TwistStamped with cmd_stamped:=true)    the robot's command

Parameters: rate_hz (40), gain (1.0 1/s), max_speed (0.1 m/s), near (0.03 m), far (0.2 m),
max_alpha (0.7), user_stamped (false), cmd_stamped (false), trigger ("timer": publish from a
timer at rate_hz; "user": publish from the user-twist callback instead, as many teleop
nodes do); and ROS's use_sim_time.

    python3 third_party_assist_node.py --ros-args -p use_sim_time:=true -r __ns:=/robot \\
        -r teleop/cmd_vel:=joy_teleop/cmd_vel -r assist/cmd_vel:=arm/cmd_vel
"""

import math

import rclpy
from geometry_msgs.msg import PoseArray, PoseStamped, Twist, TwistStamped
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


class NearestGoalBlend(Node):
    def __init__(self):
        super().__init__("nearest_goal_blend")
        self.rate_hz = self.declare_parameter("rate_hz", 40.0).value
        self.gain = self.declare_parameter("gain", 1.0).value
        self.max_speed = self.declare_parameter("max_speed", 0.1).value
        self.near = self.declare_parameter("near", 0.03).value
        self.far = self.declare_parameter("far", 0.2).value
        self.max_alpha = self.declare_parameter("max_alpha", 0.7).value
        self.user_stamped = self.declare_parameter("user_stamped", False).value
        self.cmd_stamped = self.declare_parameter("cmd_stamped", False).value
        self.trigger = self.declare_parameter("trigger", "timer").value
        if self.trigger not in ("timer", "user"):
            raise ValueError(f"trigger: expected 'timer' or 'user', got {self.trigger!r}")
        self.user = None
        self.ee = None
        self.targets = []
        self.pub = self.create_publisher(TwistStamped if self.cmd_stamped else Twist, "assist/cmd_vel", 10)
        self.create_subscription(TwistStamped if self.user_stamped else Twist, "teleop/cmd_vel", self.on_user, 10)
        self.create_subscription(PoseStamped, "ee_pose", self.on_pose, 10)
        self.create_subscription(PoseArray, "goals", self.on_goals, LATCHED)
        if self.trigger == "timer":
            self.create_timer(1.0 / self.rate_hz, self.on_timer)

    def on_user(self, msg):
        self.user = msg.twist if self.user_stamped else msg
        if self.trigger == "user":
            self.on_timer()

    def on_pose(self, msg):
        self.ee = msg.pose.position

    def on_goals(self, msg):
        self.targets = [(p.position.x, p.position.y, p.position.z) for p in msg.poses]

    def on_timer(self):
        out = Twist()
        if self.user is not None:
            out.linear.x, out.linear.y, out.linear.z = self.user.linear.x, self.user.linear.y, self.user.linear.z
        if self.ee is not None and self.targets:
            e = (self.ee.x, self.ee.y, self.ee.z)
            target = min(self.targets, key=lambda t: math.dist(t, e))
            d = math.dist(target, e)
            alpha = self.max_alpha * min(1.0, max(0.0, (self.far - d) / (self.far - self.near)))
            v = [self.gain * (t - x) for t, x in zip(target, e, strict=True)]
            speed = math.hypot(*v)
            if speed > self.max_speed:
                v = [c * self.max_speed / speed for c in v]
            out.linear.x = (1.0 - alpha) * out.linear.x + alpha * v[0]
            out.linear.y = (1.0 - alpha) * out.linear.y + alpha * v[1]
            out.linear.z = (1.0 - alpha) * out.linear.z + alpha * v[2]
        if self.cmd_stamped:
            stamped = TwistStamped()
            stamped.header.stamp = self.get_clock().now().to_msg()
            stamped.header.frame_id = "base_link"
            stamped.twist = out
            self.pub.publish(stamped)
        else:
            self.pub.publish(out)


def main(args=None):
    rclpy.init(args=args)
    node = NearestGoalBlend()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
