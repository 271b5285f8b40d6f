# Lynxmotion's standard AL5D conventions: no truncation, no horn offsets.
# Servo angle 0..180° ↔ 500..2500 µs; wrist rotate on channel 4, gripper on 5.
# Copy this file and adjust offsets for your own arm (docs/robot.md, "Calibration").
name: default
description: Lynxmotion AL5D with an SSC-32/SSC-32U, standard conventions
port: /dev/ttyUSB0
baud: 115200
links: {base_height: 2.65, humerus: 5.75, ulna: 7.375, gripper: 3.94}
servos:
  base:         {channel: 0, min: 500, max: 2500}
  shoulder:     {channel: 1, min: 500, max: 2500}
  elbow:        {channel: 2, min: 500, max: 2500}
  wrist:        {channel: 3, min: 500, max: 2500}
  wrist_rotate: {channel: 4, min: 500, max: 2500}
  gripper:      {channel: 5, min: 1000, max: 2500}
pulse_mapping: {at_0_deg: 500, at_180_deg: 2500}
gripper_mapping: {open_pulse: 1000, closed_pulse: 2500}
quantize: round
truncate_ik_angles: false
workspace:
  height: {min: 1, max: 5}
  distance: {min: 3, max: 10}
  heading: {min: -90, max: 90}
  wrist_angle: {min: -90, max: 0}
  wrist_rotation: {min: 60, max: 90}
  gripper: {min: 0, max: 100}
rest: {height: 4.0, distance: 5.0, heading: 0.0, wrist_angle: -45.0, wrist_rotation: 75.0, gripper: 100.0}
motion: {move_time_ms: 1000, jog_move_ms: 150, safe_stop_speed: 400, jog_step: 0.02}
