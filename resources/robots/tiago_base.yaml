# PAL Robotics TIAGo Base (the PMB2 mobile base), as used in Safin et al. 2021, Sect. 5.
#
# Sources and assumptions:
# - drive, footprint, max speed: PAL's TIAGo Base datasheet — differential drive, round base
#   of 54 cm diameter, max speed 1 m/s.
# - height 0.30 m and mass 35 kg: approximately the bare base (datasheet order of magnitude);
#   only used for the collision body and its inertia, not for behaviour.
# - acceleration / turn limits: ASSUMED, in the range of PAL's pmb2_navigation local planner
#   settings (acc_lim_x ~0.5-1.0, max_vel_theta ~1.0); a conservative indoor choice.
# - lidar: Hokuyo URG-04LX-UG01 (paper: "URG-04LX-UG1"): 240 deg, 5.6 m max range, 10 Hz
#   (100 ms scan), 0.352 deg step -> 683 steps over 240 deg. Mounted ~0.20 m ahead of the base
#   centre (PMB2 URDF base_laser_link x = 0.202 m).
name: tiago_base
drive: differential
footprint:
  kind: circle
  diameter_m: 0.54
limits:
  max_speed_mps: 1.0
  max_accel_mps2: 0.6
  max_decel_mps2: 1.0
  max_yaw_rate_radps: 1.2
  max_yaw_accel_radps2: 2.0
height_m: 0.30
mass_kg: 35.0
lidar:
  model: Hokuyo URG-04LX-UG01
  fov_deg: 240.0
  range_m: 5.6
  rate_hz: 10.0
  full_rays: 683
  # rays actually cast; full fidelity by default, RobotModel.with_lidar_rays(n) for coarse scans
  rays: 683
  offset_x_m: 0.202
