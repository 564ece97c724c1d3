name: soak_aws_hospital_20261226_67
map: aws_hospital
robots:
- name: tiago_1
  model: tiago_base
  start:
    x: 11.33
    y: 6.23
    yaw: 1.214
- name: ridgeback_2
  model: ridgeback
  start:
    x: 8.38
    y: -27.93
    yaw: 3.053
- name: tiago_3
  model: tiago_base
  start:
    x: -1.52
    y: -4.07
    yaw: 2.789
- name: tiago_4
  model: tiago_base
  start:
    x: -9.78
    y: -26.98
    yaw: 1.941
- name: tiago_5
  model: tiago_base
  start:
    x: 2.93
    y: -18.02
    yaw: 1.399
- name: ridgeback_6
  model: ridgeback
  start:
    x: -9.28
    y: -13.12
    yaw: -1.769
- name: ridgeback_7
  model: ridgeback
  start:
    x: -8.52
    y: -27.02
    yaw: -0.983
- name: tiago_8
  model: tiago_base
  start:
    x: -8.12
    y: -28.48
    yaw: -0.931
tasks:
- robot: tiago_1
  goal: ward_w1
  priority: 2
  task_type: lab_sample
  wait_time: 3.72
  at: 27.83
- robot: tiago_1
  goal: office_e
  priority: 4
  task_type: meals
  wait_time: 1.57
  at: 13.15
- robot: tiago_1
  goal: ward_w1
  priority: 3
  task_type: pickup
  wait_time: 4.24
  at: 18.14
- robot: tiago_1
  goal: operating_room_e
  priority: 9
  task_type: controlled_sample
  wait_time: 1.97
  at: 23.21
  secure: false
- robot: ridgeback_2
  goal: office_e
  priority: 6
  task_type: delivery
  wait_time: 1.47
  at: 11.12
- robot: ridgeback_2
  goal: ward_w1
  priority: 0
  task_type: pickup
  wait_time: 0.48
  at: 14.88
- robot: ridgeback_2
  goal: recovery_ward_s
  priority: 3
  task_type: linen
  wait_time: 0.65
  at: 18.98
- robot: ridgeback_2
  goal: ward_w2
  priority: 5
  task_type: medication
  wait_time: 3.88
  at: 6.95
  secure: false
- robot: tiago_3
  goal: recovery_ward_s
  priority: 6
  task_type: linen
  wait_time: 2.32
  at: 46.45
- robot: tiago_4
  goal: supply_ne
  priority: 8
  task_type: lab_sample
  wait_time: 1.14
  at: 0.91
- robot: tiago_5
  goal: office_e
  priority: 4
  task_type: controlled_sample
  wait_time: 3.82
  at: 37.07
  secure: false
- robot: tiago_5
  goal: storage_nw
  priority: 2
  task_type: lab_sample
  wait_time: 2.87
  at: 4.19
- robot: tiago_5
  goal: ward_e2
  priority: 6
  task_type: pickup
  wait_time: 3.99
  at: 19.76
- robot: ridgeback_6
  goal: elevator_lobby
  priority: 1
  task_type: waste
  wait_time: 1.19
  at: 47.06
- robot: ridgeback_6
  goal: staff_break_room
  priority: 2
  task_type: lab_sample
  wait_time: 4.96
  at: 44.66
- robot: ridgeback_6
  goal: ward_e2
  priority: 0
  task_type: linen
  wait_time: 2.27
  at: 12.69
- robot: ridgeback_6
  goal: staff_break_room
  priority: 0
  task_type: medication
  wait_time: 2.24
  at: 43.0
  secure: false
- robot: ridgeback_7
  goal: office_e
  priority: 1
  task_type: delivery
  wait_time: 2.2
  at: 24.7
- robot: ridgeback_7
  goal: ward_w2
  priority: 0
  task_type: delivery
  wait_time: 2.12
  at: 0.67
- robot: tiago_8
  goal: office_e
  priority: 4
  task_type: meals
  wait_time: 3.3
  at: 44.43
- robot: tiago_8
  goal: reception
  priority: 2
  task_type: delivery
  wait_time: 3.56
  at: 45.6
- robot: tiago_8
  goal: staff_break_room
  priority: 0
  task_type: linen
  wait_time: 3.86
  at: 44.69
- robot: tiago_8
  goal: reception
  priority: 5
  task_type: medication
  wait_time: 4.89
  at: 33.45
  secure: false
options:
  traffic_rules: true
  preempt: true
  seed: 0
  max_sim_time: 600.0
