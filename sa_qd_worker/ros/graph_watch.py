"""What the arm node reads off the ROS graph: are its peers connected, is there one commander.

The arm's topics are matched against the graph (matched counts and endpoint info) before an
episode starts (:meth:`GraphWatch.peers_missing`), while it runs (the one-commander rule,
:meth:`GraphWatch.extra_publishers`, docs/topics.md "One commander per episode") and, on the
standard contract, before an episode starts on a changed graph (:meth:`GraphWatch.settled`).
rclpy 7.1 gives no publisher GID per message, and its EventsExecutor fails on callbacks that
take the message info (SystemError): so the checks read the graph, not the messages.
"""

from __future__ import annotations

import time
from typing import Any

from rclpy.node import Node

__all__ = ["COMMANDERS", "NAME_WAIT_S", "SETTLE_S", "UNNAMED", "GraphWatch"]

#: Subscriptions under the one-commander rule (docs/topics.md): the robot's command and the
#: user's (``human/cmd_vel``; ``sim_user/cmd_vel`` on the standard contract). Checked on the
#: graph (matched publisher counts).
COMMANDERS = ("robot_cmd", "user_cmd", "user_sim")
#: The node name rmw gives an endpoint whose node's name has not reached the graph yet
#: (a publisher is matched a little before ``ros_discovery_info`` names its node).
UNNAMED = "_NODE_NAME_UNKNOWN_"
#: A second commander seen before its node's name: the episode is held (no tick) this long
#: [s] at most, so the error can name it.
NAME_WAIT_S = 1.0
#: Standard contract: the graph (endpoint GIDs and matched counts) must look the same for
#: this long [s] (wall) before an episode starts on a changed graph, so a node that just
#: joined has all its subscriptions matched (volatile topics lose what is published before a
#: match; rclpy's clock subscription is best effort: it never gets a lost clock again).
SETTLE_S = 0.5


class GraphWatch:
    """Graph checks over the arm node's endpoints.

    Args:
        node: the arm node (graph queries).
        pubs: key -> publisher of every recorded topic the arm publishes.
        subs: key -> subscription of every topic it subscribes.
        topics: key -> (resolved topic name, message type, latched).
        standard: the standard contract (other peers, the arm publishes ``human/cmd_vel``).
        robot_stamped: the standard contract's command is a TwistStamped (for the hints).
        live_tf: name -> the live (unrecorded) tf publishers (part of the graph signature).
    """

    def __init__(self, node: Node, *, pubs: dict[str, Any], subs: dict[str, Any],
                 topics: dict[str, tuple[str, str, bool]], standard: bool, robot_stamped: bool,
                 live_tf: dict[str, Any]) -> None:
        self.node = node
        self.pubs = pubs
        self.subs = subs
        self.topics = topics
        self.standard = standard
        self.robot_stamped = robot_stamped
        self.live_tf = live_tf
        self._sig: tuple = ()
        self._sig_t = 0.0
        self._started_sig: tuple = ()

    def peers_missing(self, cfg: Any, assist: bool = True) -> list[str]:
        """What an episode of config ``cfg`` (an EpisodeConfig) still waits for on the graph:
        matched subscribers of ``ee_pose`` (the human and the assistance node), matched
        publishers of ``cmd_vel`` / ``belief`` / ``human/cmd_vel`` / ``episode_ack``. Empty
        when everything is connected. ``assist=False`` leaves the assistance node out."""
        if self.standard:
            return self._standard_peers_missing(cfg, assist)
        missing = []
        n_pose = int(cfg.wait_human) + int(cfg.wait_assist and assist)
        if self.pubs["ee_pose"].get_subscription_count() < n_pose:
            missing.append(f"{n_pose} subscriber(s) of {self.topics['ee_pose'][0]}")
        need = [("robot_cmd", assist), ("belief", assist and (cfg.need_belief or cfg.wait_assist)),
                ("user_cmd", cfg.wait_human), ("episode_ack", cfg.wait_human)]
        for key, needed in need:
            if needed and self.subs[key].get_publisher_count() < 1:
                missing.append(f"a publisher of {self.topics[key][0]}{self.type_hint(key)}")
        return missing + self.extra_publishers()

    def _standard_peers_missing(self, cfg: Any, assist: bool) -> list[str]:
        missing = []
        if cfg.wait_human:
            if self.pubs["ee_pose"].get_subscription_count() < 1:
                missing.append(f"a subscriber of {self.topics['ee_pose'][0]} (human node)")
            for key in ("user_sim", "episode_ack"):
                if self.subs[key].get_publisher_count() < 1:
                    missing.append(f"a publisher of {self.topics[key][0]} (human node)")
        if assist:
            if self.subs["robot_cmd"].get_publisher_count() < 1:
                kind = "TwistStamped" if self.robot_stamped else "Twist"
                missing.append(f"a publisher of {self.topics['robot_cmd'][0]} ({kind}, reliable: your node's command)"
                               + self.type_hint("robot_cmd"))
            if cfg.lockstep and self.pubs["clock"].get_subscription_count() < 1:
                clock = self.topics["clock"][0]
                missing.append(f"a subscriber of {clock} (start your node with use_sim_time:=true and "
                               f"-r /clock:={clock}; a node that ignores sim time needs --stepping wall-clock)")
        return missing + self.extra_publishers()

    def publisher_nodes(self, topic: str) -> list[str]:
        """``<namespace>/<name> (<type>)`` of every publisher of ``topic`` on the graph."""
        out = []
        for info in self.node.get_publishers_info_by_topic(topic):
            if info.node_name == UNNAMED:
                out.append(f"a node the graph does not name ({info.topic_type})")
                continue
            ns = info.node_namespace.rstrip("/")
            out.append(f"{ns}/{info.node_name} ({info.topic_type})")
        return out

    def commanders_unnamed(self) -> bool:
        """A command topic with more than one publisher has one whose node is not named yet."""
        topics = {self.topics[key][0] for key in COMMANDERS if key in self.subs}
        if self.standard:
            topics.add(self.topics["user_cmd"][0])
        return any(info.node_name == UNNAMED for topic in topics
                   for info in self.node.get_publishers_info_by_topic(topic))

    def type_hint(self, key: str) -> str:
        """``": found only ..."`` when the graph has publishers of the topic of another type."""
        topic, mtype, _ = self.topics[key]
        others = [n for n in self.publisher_nodes(topic) if not n.endswith(f"({mtype})")]
        if not others:
            return ""
        hint = f" ({mtype}); found only {', '.join(others)}: a publisher of another type never matches"
        if key == "robot_cmd" and self.standard:
            hint += " (TwistStamped commands need the worker's --robot-stamped, Twist ones its absence)"
        return hint

    def extra_publishers(self) -> list[str]:
        """The one-commander rule: one publisher per command topic (the standard contract's
        ``human/cmd_vel`` only the arm itself). Entries say which topic has more and whose."""
        out = []
        checks = [(key, self.subs[key].get_publisher_count()) for key in COMMANDERS if key in self.subs]
        if self.standard:
            checks.append(("user_cmd", self.node.count_publishers(self.topics["user_cmd"][0])))
        for key, n in checks:
            if n > 1:
                topic = self.topics[key][0]
                out.append(f"one publisher of {topic} (found {n}: {', '.join(self.publisher_nodes(topic))}; "
                           f"one commander per episode: stop the others)")
        return out

    def robot_publisher_count(self) -> int:
        """Matched publishers of the robot command topic."""
        return self.subs["robot_cmd"].get_publisher_count()

    def signature(self) -> tuple:
        """The other side of every topic the arm touches: per topic the endpoint GIDs on the
        graph (subscribers of what it publishes, publishers of what it subscribes) and the
        matched count. A restarted node has new GIDs even where the counts are the old ones."""
        sig: list = []
        for pub in (*self.pubs.values(), *self.live_tf.values()):
            infos = self.node.get_subscriptions_info_by_topic(pub.topic_name)
            sig += [tuple(sorted(tuple(i.endpoint_gid) for i in infos)), pub.get_subscription_count()]
        for sub in self.subs.values():
            infos = self.node.get_publishers_info_by_topic(sub.topic_name)
            sig += [tuple(sorted(tuple(i.endpoint_gid) for i in infos)), sub.get_publisher_count()]
        return tuple(sig)

    def settled(self) -> bool:
        """Standard contract: the endpoints of every topic (GIDs and matched counts,
        :meth:`signature`) have not changed for :data:`SETTLE_S` (or are those of the
        last episode's start)."""
        sig = self.signature()
        now = time.monotonic()
        if sig != self._sig:
            self._sig, self._sig_t = sig, now
        if sig == self._started_sig or now - self._sig_t >= SETTLE_S:
            self._started_sig = sig
            return True
        return False
