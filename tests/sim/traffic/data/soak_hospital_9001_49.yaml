name: soak_hospital_9001_49
map: hospital
robots:
- name: ridgeback_1
  model: ridgeback
  start:
    x: 26.08
    y: 15.73
    yaw: 1.481
- name: tiago_2
  model: tiago_base
  start:
    x: 30.83
    y: 20.38
    yaw: 1.994
- name: ridgeback_3
  model: ridgeback
  start:
    x: 17.23
    y: 9.12
    yaw: -1.486
- name: tiago_4
  model: tiago_base
  start:
    x: 29.73
    y: 18.82
    yaw: 2.391
- name: ridgeback_5
  model: ridgeback
  start:
    x: 44.38
    y: 4.33
    yaw: -2.965
tasks:
- robot: ridgeback_1
  goal: waiting_area
  priority: 6
  task_type: lab_sample
  wait_time: 4.72
  at: 54.06
- robot: ridgeback_1
  goal: waiting_area
  priority: 0
  task_type: controlled_sample
  wait_time: 0.02
  at: 9.47
  secure: false
- robot: ridgeback_1
  goal: storage_b
  priority: 8
  task_type: linen
  wait_time: 0.54
  at: 54.82
- robot: ridgeback_1
  goal: storage_c
  priority: 7
  task_type: controlled_sample
  wait_time: 2.9
  at: 22.04
  secure: false
- robot: tiago_2
  goal: storage_b
  priority: 2
  task_type: linen
  wait_time: 4.62
  at: 32.49
- robot: tiago_2
  goal: ward_c
  priority: 9
  task_type: medication
  wait_time: 4.69
  at: 36.38
  secure: false
- robot: ridgeback_3
  goal: ward_b
  priority: 7
  task_type: pickup
  wait_time: 3.61
  at: 36.45
- robot: tiago_4
  goal: reception
  priority: 1
  task_type: delivery
  wait_time: 2.57
  at: 10.63
- robot: ridgeback_5
  goal: ward_d
  priority: 0
  task_type: delivery
  wait_time: 3.55
  at: 38.59
- robot: ridgeback_5
  goal: waiting_area
  priority: 0
  task_type: controlled_sample
  wait_time: 1.27
  at: 58.41
  secure: false
options:
  traffic_rules: true
  preempt: true
  seed: 0
  max_sim_time: 600.0
