# myCobot 280 configuration for the real-robot tasks (tasks/mycobot/README.md). Copy it to mycobot280.yaml
# in the folder you run `harness` from (or point $HARNESS_MYCOBOT_CONFIG at your copy) and edit it.
# Units: millimetres and degrees, in the vendor's base frame (get_coords / send_coords).

port: /dev/ttyUSB0          # the arm's USB serial device (ls /dev/ttyUSB* /dev/ttyACM*)
baud: 115200                # myCobot 280 M5 / Pi: 115200
control_hz: 10              # the control loop's rate; each step returns one period after the last
speed: 40                   # send_coords speed (1-100) while streaming targets
home: [150.0, -60.0, 250.0, -180.0, 0.0, -45.0]  # the reset pose [x, y, z, rx, ry, rz] (tool down)
home_speed: 15              # slow approach to home at every reset
home_step_mm: 3             # the approach streams a straight line, this far per control period (<= step_mm)
home_step_deg: 2            # (<= step_deg)
home_timeout_s: 20          # (0, 300]: not home by then stops the arm
home_tolerance_mm: 5        # (0, 20]

# Required: the box the end effector must stay in (must lie inside the vendor envelope x, y +-281 mm,
# z -70..412 mm). Calibrate it on your table (tasks/mycobot/README.md): targets are clipped to it, and a
# measured position more than breach_margin_mm outside it stops the arm.
workspace:
  x: [60, 250]
  y: [-180, 180]
  z: [40, 300]
breach_margin_mm: 15        # (0, 50]
orientation_limits_deg: {rx: 30, ry: 30, rz: 90}  # targets stay within these of home's orientation
breach_margin_deg: 10       # measured beyond the limits by more than this stops the arm

step_mm: 10                 # action 1.0 = 10 mm per step (also the per-step cap)
step_deg: 5                 # rotation per step at action 1.0
max_lead_mm: 30             # a target is at most this far from the measured position (no wind-up)
max_lead_deg: 15
tracking_error_mm: 20       # measured this far from the target (below max_lead_mm) ...
tracking_error_s: 1.0       # ... for longer than this stops the arm (blocked, or not following)
max_joint_step_deg: 30      # a joint turning more than this between two reads stops the arm
rate_tolerance: 0.5

gripper:
  open: 100                 # gripper value for action -1 (0-100)
  closed: 0                 # for action +1
  speed: 50
  holding_above: 8          # closed but reading more than this: the fingers are on an object

camera: null                # the wrist camera for the *_rgb tasks, e.g. {device: 0}

# Calibrated object positions per task (jog the arm to each mark and read get_coords).
tasks:
  target_grasp:
    items: [[190, -70, 70], [190, 0, 70], [190, 70, 70]]  # grasp points; one is the target per episode
    item_names: [red, green, blue]
    hover_mm: 60
    lift_mm: 50
    rotate_deg: 30
    dwell_steps: 10         # steps held lifted and turned for success
    grasp_tolerance_mm: 20
  high_shelf:
    object: [190, -70, 70]
    shelf: [160, 120, 220, 0]  # release pose x, y, z (mm) and wrist turn rz (deg) relative to home
    pose_tolerance_mm: 10
    pose_tolerance_deg: 10
    hover_mm: 50
  stacking:
    blocks: [[190, 60, 60], [190, -60, 60], [150, -60, 60]]  # the first is the base
    block_height_mm: 25
    pose_tolerance_mm: 10
    hover_mm: 50
