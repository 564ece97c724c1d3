name: soak_hospital_86420_20
map: hospital
robots:
- name: ridgeback_1
  model: ridgeback
  start:
    x: 10.68
    y: 6.18
    yaw: 2.661
- name: tiago_2
  model: tiago_base
  start:
    x: 45.73
    y: 23.33
    yaw: 1.429
- name: ridgeback_3
  model: ridgeback
  start:
    x: 1.53
    y: 24.53
    yaw: -1.073
- name: tiago_4
  model: tiago_base
  start:
    x: 7.73
    y: 7.73
    yaw: 1.592
- name: ridgeback_5
  model: ridgeback
  start:
    x: 2.78
    y: 20.68
    yaw: -2.421
- name: ridgeback_6
  model: ridgeback
  start:
    x: 29.43
    y: 15.53
    yaw: 0.63
- name: ridgeback_7
  model: ridgeback
  start:
    x: 7.58
    y: 3.98
    yaw: -1.59
- name: ridgeback_8
  model: ridgeback
  start:
    x: 5.03
    y: 1.07
    yaw: -1.596
tasks:
- robot: ridgeback_1
  goal: lab
  priority: 0
  task_type: lab_sample
  wait_time: 2.54
  at: 18.57
- robot: tiago_2
  goal: ward_d
  priority: 1
  task_type: waste
  wait_time: 4.48
  at: 9.7
- robot: tiago_2
  goal: ward_f
  priority: 7
  task_type: lab_sample
  wait_time: 2.99
  at: 27.97
- robot: tiago_2
  goal: ward_a
  priority: 8
  task_type: waste
  wait_time: 4.67
  at: 20.08
- robot: tiago_2
  goal: pharmacy
  priority: 3
  task_type: medication
  wait_time: 0.48
  at: 21.73
  secure: false
- robot: ridgeback_3
  goal: ward_b
  priority: 0
  task_type: pickup
  wait_time: 0.79
  at: 14.75
- robot: ridgeback_3
  goal: waiting_area
  priority: 5
  task_type: medication
  wait_time: 5.0
  at: 39.14
  secure: false
- robot: ridgeback_3
  goal: ward_d
  priority: 3
  task_type: controlled_sample
  wait_time: 3.89
  at: 36.42
  secure: false
- robot: ridgeback_3
  goal: ward_b
  priority: 5
  task_type: lab_sample
  wait_time: 2.44
  at: 10.64
- robot: tiago_4
  goal: storage_c
  priority: 3
  task_type: medication
  wait_time: 2.19
  at: 21.7
  secure: false
- robot: tiago_4
  goal: ward_d
  priority: 2
  task_type: pickup
  wait_time: 1.3
  at: 2.59
- robot: tiago_4
  goal: ward_d
  priority: 8
  task_type: pickup
  wait_time: 1.7
  at: 16.58
- robot: tiago_4
  goal: storage_a
  priority: 6
  task_type: waste
  wait_time: 4.74
  at: 51.88
- robot: ridgeback_5
  goal: admissions
  priority: 5
  task_type: waste
  wait_time: 1.86
  at: 35.96
- robot: ridgeback_5
  goal: ward_e
  priority: 6
  task_type: pickup
  wait_time: 4.81
  at: 33.15
- robot: ridgeback_6
  goal: ward_c
  priority: 7
  task_type: meals
  wait_time: 4.16
  at: 47.9
- robot: ridgeback_6
  goal: lab
  priority: 3
  task_type: waste
  wait_time: 4.88
  at: 37.18
- robot: ridgeback_6
  goal: ward_e
  priority: 2
  task_type: linen
  wait_time: 1.6
  at: 37.69
- robot: ridgeback_7
  goal: ward_d
  priority: 1
  task_type: waste
  wait_time: 4.14
  at: 9.89
- robot: ridgeback_7
  goal: break_room
  priority: 9
  task_type: pickup
  wait_time: 0.74
  at: 43.2
- robot: ridgeback_7
  goal: ward_c
  priority: 4
  task_type: lab_sample
  wait_time: 3.71
  at: 15.97
- robot: ridgeback_8
  goal: break_room
  priority: 2
  task_type: pickup
  wait_time: 0.82
  at: 40.84
options:
  traffic_rules: true
  preempt: true
  seed: 0
  max_sim_time: 600.0
