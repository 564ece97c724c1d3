# The same shift with one TIAGo fewer (compare the two reports).
# The shift report's example (README, docs/shift_report/): 36 tasks for "any robot" over about
# 20 minutes on the bundled hospital, mixed types and priorities; priority 6+ due in 60 s,
# 4-5 in 150 s (deadlines), the medication secure (a PIN, met at reception).
#   hospital-fleet simulate docs/shift_report/hospital_shift_2_robots.yaml --out OUT --db OUT/tasks.db
#   hospital-fleet report --db OUT/tasks.db --out docs/shift_report
name: hospital_shift_2_robots
map: hospital
robots:
  - {name: tiago_1, model: tiago_base, start: pharmacy}
  - {name: ridgeback_1, model: ridgeback, start: ward_a}
tasks:
  - {robot: any, goal: storage_b, priority: 4, task_type: delivery, wait_time: 8.0, at: 0.0, deadline: 150}
  - {robot: any, goal: storage_b, priority: 2, task_type: pickup, wait_time: 3.0, at: 25.0}
  - {robot: any, goal: ward_c, priority: 2, task_type: pickup, wait_time: 3.0, at: 50.0}
  - {robot: any, goal: ward_a, priority: 3, task_type: pickup, wait_time: 5.0, at: 75.0}
  - {robot: any, goal: ward_a, priority: 5, task_type: pickup, wait_time: 5.0, at: 100.0, deadline: 150}
  - {robot: any, goal: reception, priority: 7, task_type: medication, wait_time: 5.0, at: 125.0, deadline: 60, pin: '4826'}
  - {robot: any, goal: ward_f, priority: 6, task_type: lab_sample, wait_time: 3.0, at: 170.0, deadline: 60}
  - {robot: any, goal: lab, priority: 4, task_type: meals, wait_time: 8.0, at: 215.0, deadline: 150}
  - {robot: any, goal: ward_f, priority: 3, task_type: linen, wait_time: 8.0, at: 250.0}
  - {robot: any, goal: sterile_supply, priority: 6, task_type: delivery, wait_time: 8.0, at: 265.0, deadline: 60}
  - {robot: any, goal: nurses_station, priority: 4, task_type: pickup, wait_time: 8.0, at: 300.0, deadline: 150}
  - {robot: any, goal: storage_c, priority: 3, task_type: linen, wait_time: 5.0, at: 325.0}
  - {robot: any, goal: ward_c, priority: 3, task_type: delivery, wait_time: 8.0, at: 350.0}
  - {robot: any, goal: pharmacy, priority: 4, task_type: delivery, wait_time: 5.0, at: 385.0, deadline: 150}
  - {robot: any, goal: storage_a, priority: 1, task_type: linen, wait_time: 5.0, at: 420.0}
  - {robot: any, goal: admissions, priority: 2, task_type: meals, wait_time: 3.0, at: 445.0}
  - {robot: any, goal: lab, priority: 4, task_type: lab_sample, wait_time: 8.0, at: 480.0, deadline: 150}
  - {robot: any, goal: storage_c, priority: 1, task_type: linen, wait_time: 5.0, at: 525.0}
  - {robot: any, goal: pharmacy, priority: 5, task_type: lab_sample, wait_time: 8.0, at: 540.0, deadline: 150}
  - {robot: any, goal: ward_c, priority: 3, task_type: pickup, wait_time: 8.0, at: 585.0}
  - {robot: any, goal: admissions, priority: 3, task_type: pickup, wait_time: 5.0, at: 630.0}
  - {robot: any, goal: nurses_station, priority: 3, task_type: pickup, wait_time: 8.0, at: 655.0}
  - {robot: any, goal: ward_d, priority: 5, task_type: pickup, wait_time: 8.0, at: 680.0, deadline: 150}
  - {robot: any, goal: ward_a, priority: 8, task_type: lab_sample, wait_time: 8.0, at: 725.0, deadline: 60}
  - {robot: any, goal: storage_c, priority: 6, task_type: delivery, wait_time: 8.0, at: 740.0, deadline: 60}
  - {robot: any, goal: ward_d, priority: 6, task_type: lab_sample, wait_time: 3.0, at: 775.0, deadline: 60}
  - {robot: any, goal: ward_b, priority: 5, task_type: lab_sample, wait_time: 5.0, at: 790.0, deadline: 150}
  - {robot: any, goal: storage_b, priority: 2, task_type: linen, wait_time: 3.0, at: 805.0}
  - {robot: any, goal: ward_b, priority: 6, task_type: lab_sample, wait_time: 5.0, at: 820.0, deadline: 60}
  - {robot: any, goal: storage_a, priority: 6, task_type: delivery, wait_time: 8.0, at: 855.0, deadline: 60}
  - {robot: any, goal: ward_f, priority: 3, task_type: linen, wait_time: 3.0, at: 870.0}
  - {robot: any, goal: ward_c, priority: 4, task_type: delivery, wait_time: 5.0, at: 885.0, deadline: 150}
  - {robot: any, goal: ward_e, priority: 5, task_type: lab_sample, wait_time: 3.0, at: 930.0, deadline: 150}
  - {robot: any, goal: admissions, priority: 4, task_type: meals, wait_time: 3.0, at: 975.0, deadline: 150}
  - {robot: any, goal: storage_b, priority: 5, task_type: delivery, wait_time: 3.0, at: 1000.0, deadline: 150}
  - {robot: any, goal: ward_d, priority: 3, task_type: linen, wait_time: 5.0, at: 1035.0}
# the pharmacy's nurse meets the medication at reception (secure: PIN custody)
recipients:
  - {station: reception, at: 140.0, pin: '4826', who: nurse_ward}
options:
  traffic_rules: true
  preempt: true
  seed: 0
  max_sim_time: 3600
