# Default joystick mapping of the sa-qd joy teleop node (sa_qd_worker/joy_teleop_node.py),
# an Xbox-style pad as the Linux joy driver reports it. Load with
#   --ros-args --params-file sa_qd_worker/config/joy_teleop.yaml
# Output twist is in the robot base frame: X forward (towards the objects), Y to the
# robot's left, Z up. The simulated user never commands more than 0.05 m/s.
/**:
  ros__parameters:
    require_enable_button: true   # move only while the dead-man button is held
    enable_button: 4              # Left shoulder button (LB): dead-man switch
    enable_turbo_button: -1       # no turbo button (-1 = disabled); e.g. 5 = right shoulder (RB)
    deadzone: 0.05                # |axis| <= 0.05 counts as centred
    axis_linear:                  # joy axis index per linear component (-1 = unused)
      x: 1                        # Left thumb stick vertical: push forward = towards the objects
      y: 0                        # Left thumb stick horizontal: push left = robot's left
      z: -1                       # no height command (the task is planar)
    scale_linear:                 # [m/s] at full deflection
      x: 0.05                     # forward speed, the simulated user's top speed
      y: 0.05                     # lateral speed
      z: 0.0                      # unused
    scale_linear_turbo:           # [m/s] at full deflection with the turbo button held
      x: 0.1                      # forward speed
      y: 0.1                      # lateral speed
      z: 0.0                      # unused
    axis_angular:                 # joy axis index per angular component (-1 = unused)
      roll: -1                    # no rotation command: the policy holds the gripper orientation
      pitch: -1                   # unused
      yaw: -1                     # unused; e.g. 3 = right thumb stick horizontal
    scale_angular:                # [rad/s] at full deflection
      roll: 0.0                   # unused
      pitch: 0.0                  # unused
      yaw: 0.0                    # unused
    scale_angular_turbo:          # [rad/s] at full deflection with the turbo button held
      roll: 0.0                   # unused
      pitch: 0.0                  # unused
      yaw: 0.0                    # unused
