# The UCF AL5D that recorded the paper's data (../shared/real/ucf-al5d-demos).
# It reproduces that robot's recorded pulse targets to the microsecond: IK angles are
# truncated to whole degrees, angle→pulse is truncated, the elbow and wrist horns sit
# -20° and +25° off, base and shoulder pulses are shifted +40 / -40 µs, and the base
# channel runs to 2540 µs at heading 90°.
name: ucf
description: UCF Lynxmotion AL5D (SSC-32U), the robot of the paper's recordings
port: /dev/ttyUSB0
baud: 115200
links: {base_height: 2.65, humerus: 5.75, ulna: 7.375, gripper: 3.94}
servos:
  base:         {channel: 0, min: 500, max: 2540, pulse_offset: 40}
  shoulder:     {channel: 1, min: 500, max: 2500, pulse_offset: -40}
  elbow:        {channel: 2, min: 500, max: 2500, angle_offset: -20}
  wrist:        {channel: 3, min: 500, max: 2500, angle_offset: 25}
  wrist_rotate: {channel: 4, min: 500, max: 2500}
  gripper:      {channel: 5, min: 1000, max: 2500}
pulse_mapping: {at_0_deg: 500, at_180_deg: 2500}
gripper_mapping: {open_pulse: 1000, closed_pulse: 2500}
quantize: truncate
truncate_ik_angles: true
workspace:
  height: {min: 1, max: 5}
  distance: {min: 3, max: 10}
  heading: {min: -90, max: 90}
  wrist_angle: {min: -90, max: 0}
  wrist_rotation: {min: 60, max: 90}
  gripper: {min: 0, max: 100}
rest: {height: 4.0, distance: 5.0, heading: 0.0, wrist_angle: -45.0, wrist_rotation: 75.0, gripper: 100.0}
motion: {move_time_ms: 1000, jog_move_ms: 150, safe_stop_speed: 400, jog_step: 0.02}
