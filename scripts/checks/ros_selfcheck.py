#!/usr/bin/env python3
"""Check the ROS 2 installation: one EvaluateScenario call between two processes.

``ros_selfcheck.py`` starts ``ros_selfcheck.py --serve`` in a child process (isolated domain,
localhost discovery, temporary log dir), calls its service once with the real generated
types and checks the echoed fields. Exit 0 on success, 1 with a reason otherwise.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

SERVICE = "sa_qd_selfcheck/evaluate"


def serve() -> int:
    import rclpy
    from rclpy.executors import ExternalShutdownException

    from sa_qd_msgs.srv import EvaluateScenario

    rclpy.init()
    node = rclpy.create_node("sa_qd_selfcheck_server")

    def handle(req: EvaluateScenario.Request, res: EvaluateScenario.Response):
        res.result.ok = True
        res.result.run_id = req.run_id
        res.result.evaluation_id = req.evaluation_id
        res.result.final_belief = [float(v) for v in req.scenario.goal_x]
        res.result.worker_id = "selfcheck"
        return res

    node.create_service(EvaluateScenario, SERVICE, handle)
    print("ready", flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def check(timeout_s: float) -> int:
    from sa_qd_worker.ros.processes import RosProcessGroup

    with RosProcessGroup() as group:
        server = group.python(str(Path(__file__).resolve()), "--serve", name="selfcheck-server")
        group.apply_to_current_process()
        import rclpy

        from sa_qd_msgs.srv import EvaluateScenario

        rclpy.init()
        node = rclpy.create_node("sa_qd_selfcheck_client")
        try:
            client = node.create_client(EvaluateScenario, SERVICE)
            t0 = time.monotonic()
            while not client.wait_for_service(timeout_sec=0.1):
                if server.poll() is not None:
                    out = server.stdout.read().decode() if server.stdout else ""
                    print(f"selfcheck: the server process exited ({server.returncode}):\n{out}",
                          file=sys.stderr)
                    return 1
                if time.monotonic() - t0 > timeout_s:
                    print(f"selfcheck: service {SERVICE} not discovered in {timeout_s} s",
                          file=sys.stderr)
                    return 1
            req = EvaluateScenario.Request(run_id="selfcheck", evaluation_id=42)
            req.scenario.goal_x = [0.05, 0.2]
            req.scenario.goal_y = [0.1, 0.1]
            future = client.call_async(req)
            while not future.done() and time.monotonic() - t0 < timeout_s:
                rclpy.spin_once(node, timeout_sec=0.05)
            if not future.done():
                print("selfcheck: no answer from the service", file=sys.stderr)
                return 1
            res = future.result().result
            if not (res.ok and res.run_id == "selfcheck" and res.evaluation_id == 42
                    and list(res.final_belief) == [0.05, 0.2]):
                print(f"selfcheck: wrong answer {res}", file=sys.stderr)
                return 1
            print(f"[setup] ROS 2 service call between two processes: ok "
                  f"({time.monotonic() - t0:.2f} s, domain {group.domain_id})")
            return 0
        finally:
            node.destroy_node()
            rclpy.try_shutdown()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--serve", action="store_true", help="run the server side")
    parser.add_argument("--timeout", type=float, default=20.0, help="seconds [s]")
    args = parser.parse_args()
    return serve() if args.serve else check(args.timeout)


if __name__ == "__main__":
    sys.exit(main())
