# The bundled hospital with the paper's three robots and recurring runs (issue 13), no operator
# needed: every 120 s tiago_1 picks up at the pharmacy and takes supplies to Ward C (not medication:
# a secure type needs its sender's PIN and cannot be scheduled); every 300 s
# whichever robot would finish soonest ("any") takes lab samples from Ward A to the laboratory.
# Each run is an ordinary task tagged with its schedule. Tasks of the same priority run in the
# order they were made, so each pickup goes before its delivery.
name: hospital_rounds
map: hospital
robots:
  - {name: tiago_1, model: tiago_base, start: pharmacy}
  - {name: tiago_2, model: tiago_base, start: sterile_supply}
  - {name: ridgeback_1, model: ridgeback, start: ward_a}
schedules:
  - {every_s: 120, from_s: 0, until_s: 600, robot: tiago_1, goal: pharmacy, priority: 5, task_type: pickup, wait_time: 5}
  - {every_s: 120, from_s: 0, until_s: 600, robot: tiago_1, goal: ward_c, priority: 5, task_type: delivery, wait_time: 5}
  - {every_s: 300, from_s: 30, until_s: 600, robot: any, goal: ward_a, priority: 4, task_type: pickup, wait_time: 5}
  - {every_s: 300, from_s: 30, until_s: 600, robot: any, goal: lab, priority: 4, task_type: lab_sample, wait_time: 5}
options:
  traffic_rules: true
  preempt: true
  max_sim_time: 900
