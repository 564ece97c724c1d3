# The paper's experiment (Safin et al. 2021, Sect. 6) on the bundled hospital: two TIAGo Base and
# one Ridgeback start in different rooms, in WAIT_FOR_GOAL, and get task sequences whose
# priorities make them meet: the Ridgeback (priority 9, urgent) drives east along the north
# corridor; tiago_1 (priority 3) comes west along the same corridor and must YIELD; tiago_2
# (priority 5) leaves Sterile Supply across the Ridgeback's path and must PASS. (Its tasks come at
# 15 s: from 14 s, since TIAGos brake before they turn round, it yielded to the Ridgeback in time
# for the Ridgeback to be gone when it would have crossed its path.)
name: paper
map: hospital
robots:
  - {name: tiago_1, model: tiago_base, start: pharmacy}
  - {name: tiago_2, model: tiago_base, start: sterile_supply}
  - {name: ridgeback_1, model: ridgeback, start: ward_a}
tasks:  # medication is a secure type (issue 13); the paper's runs have no recipients: secure: false
  - {robot: ridgeback_1, goal: ward_c, priority: 9, task_type: medication, secure: false, wait_time: 5.0, at: 0.0}
  - {robot: tiago_1, goal: ward_a, priority: 3, task_type: linen, wait_time: 3.0, at: 8.0}
  - {robot: tiago_2, goal: ward_b, priority: 5, task_type: delivery, wait_time: 3.0, at: 15.0}
  - {robot: ridgeback_1, goal: lab, priority: 7, task_type: lab_sample, at: 1.0}
  - {robot: tiago_1, goal: storage_c, priority: 2, task_type: pickup, at: 8.0}
  - {robot: tiago_2, goal: pharmacy, priority: 4, task_type: pickup, at: 15.0}
options:
  traffic_rules: true
  preempt: true
  seed: 0
  max_sim_time: 600
