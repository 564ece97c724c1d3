# Clearpath Ridgeback omnidirectional platform, as used in Safin et al. 2021, Sect. 5.
#
# Sources and assumptions:
# - drive, footprint, max speed, mass: Clearpath's Ridgeback datasheet — four mecanum wheels
#   (omnidirectional), 960 x 793 mm external dimensions (0.96 x 0.79 m here), max speed 1.1 m/s, 135 kg weight.
# - height 0.31 m: approximately the chassis height of the datasheet (296 mm + the top plate).
# - acceleration / turn limits: ASSUMED, of the order of ridgeback_control's defaults
#   (linear acceleration ~1 m/s^2, angular ~2 rad/s); a conservative indoor choice for a
#   135 kg platform.
# - lidar: Hokuyo UST-10LX: 270 deg, 10 m guaranteed range, 40 Hz (25 ms scan), 0.25 deg
#   step -> 1081 steps over 270 deg. Front-mounted, ~0.20 m ahead of the centre (ASSUMED,
#   from the Ridgeback URDF front_laser mount).
name: ridgeback
drive: omnidirectional
footprint:
  kind: rect
  length_m: 0.96
  width_m: 0.79
limits:
  max_speed_mps: 1.1
  max_accel_mps2: 0.8
  max_decel_mps2: 1.2
  max_yaw_rate_radps: 1.5
  max_yaw_accel_radps2: 2.0
height_m: 0.31
mass_kg: 135.0
lidar:
  model: Hokuyo UST-10LX
  fov_deg: 270.0
  range_m: 10.0
  rate_hz: 40.0
  full_rays: 1081
  rays: 1081
  offset_x_m: 0.20
