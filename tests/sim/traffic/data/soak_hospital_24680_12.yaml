name: soak_hospital_24680_12
map: hospital
robots:
- name: tiago_1
  model: tiago_base
  start:
    x: 34.02
    y: 6.93
    yaw: -3.103
- name: ridgeback_2
  model: ridgeback
  start:
    x: 39.12
    y: 8.78
    yaw: 0.372
- name: tiago_3
  model: tiago_base
  start:
    x: 11.28
    y: 7.48
    yaw: 1.522
- name: ridgeback_4
  model: ridgeback
  start:
    x: 7.62
    y: 9.58
    yaw: -0.188
- name: ridgeback_5
  model: ridgeback
  start:
    x: 45.88
    y: 24.68
    yaw: -0.73
- name: tiago_6
  model: tiago_base
  start:
    x: 46.53
    y: 13.68
    yaw: 1.611
- name: ridgeback_7
  model: ridgeback
  start:
    x: 16.23
    y: 23.48
    yaw: -1.421
- name: tiago_8
  model: tiago_base
  start:
    x: 39.88
    y: 22.33
    yaw: 0.731
tasks:
- robot: tiago_1
  goal: ward_b
  priority: 3
  task_type: controlled_sample
  wait_time: 2.24
  at: 59.17
  secure: false
- robot: tiago_1
  goal: sterile_supply
  priority: 8
  task_type: meals
  wait_time: 0.19
  at: 24.24
- robot: ridgeback_2
  goal: waiting_area
  priority: 9
  task_type: controlled_sample
  wait_time: 0.62
  at: 25.19
  secure: false
- robot: ridgeback_2
  goal: nurses_station
  priority: 3
  task_type: medication
  wait_time: 0.82
  at: 45.18
  secure: false
- robot: ridgeback_2
  goal: ward_b
  priority: 9
  task_type: delivery
  wait_time: 4.77
  at: 1.23
- robot: ridgeback_2
  goal: reception
  priority: 3
  task_type: waste
  wait_time: 2.67
  at: 2.77
- robot: tiago_3
  goal: nurses_station
  priority: 1
  task_type: lab_sample
  wait_time: 2.45
  at: 20.84
- robot: tiago_3
  goal: waiting_area
  priority: 3
  task_type: linen
  wait_time: 1.39
  at: 51.24
- robot: tiago_3
  goal: ward_a
  priority: 3
  task_type: linen
  wait_time: 4.1
  at: 45.28
- robot: ridgeback_4
  goal: nurses_station
  priority: 7
  task_type: delivery
  wait_time: 0.12
  at: 43.58
- robot: ridgeback_4
  goal: pharmacy
  priority: 0
  task_type: medication
  wait_time: 3.49
  at: 17.0
  secure: false
- robot: ridgeback_5
  goal: lab
  priority: 4
  task_type: lab_sample
  wait_time: 1.99
  at: 46.69
- robot: ridgeback_5
  goal: storage_a
  priority: 6
  task_type: lab_sample
  wait_time: 3.07
  at: 41.41
- robot: tiago_6
  goal: storage_a
  priority: 9
  task_type: pickup
  wait_time: 0.9
  at: 43.7
- robot: tiago_6
  goal: pharmacy
  priority: 9
  task_type: pickup
  wait_time: 2.83
  at: 0.5
- robot: ridgeback_7
  goal: sterile_supply
  priority: 4
  task_type: medication
  wait_time: 2.74
  at: 24.91
  secure: false
- robot: tiago_8
  goal: pharmacy
  priority: 3
  task_type: linen
  wait_time: 3.36
  at: 55.97
- robot: tiago_8
  goal: storage_c
  priority: 2
  task_type: pickup
  wait_time: 4.68
  at: 10.56
- robot: tiago_8
  goal: storage_b
  priority: 7
  task_type: pickup
  wait_time: 1.94
  at: 55.94
options:
  traffic_rules: true
  preempt: true
  seed: 0
  max_sim_time: 600.0
