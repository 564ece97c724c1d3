# From hospital soak 20261221 #5: its two TIAGos alone, the p3's task 1.6 s earlier, so they meet
# at the south-east junction as they did among four robots.
name: soak_hospital_20261221_5_pair
map: hospital
robots:
- name: tiago_1
  model: tiago_base
  start:
    x: 40.38
    y: 10.68
    yaw: 1.363
- name: tiago_4
  model: tiago_base
  start:
    x: 47.18
    y: 3.28
    yaw: 1.665
tasks:
- robot: tiago_1
  goal: pharmacy
  priority: 5
  task_type: medication
  wait_time: 0.93
  at: 55.11
  secure: false
- robot: tiago_4
  goal: nurses_station
  priority: 3
  task_type: lab_sample
  wait_time: 0.68
  at: 53.24
options:
  traffic_rules: true
  preempt: true
  seed: 0
  max_sim_time: 200.0
