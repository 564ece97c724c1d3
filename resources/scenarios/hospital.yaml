# The console's default world: the bundled hospital with the paper's three robots
# (two TIAGo Base, one Clearpath Ridgeback, Safin et al. 2021 Sect. 5-6), each in its own room,
# all in WAIT_FOR_GOAL. Tasks come from the operator.
name: hospital
map: hospital
robots:
  - {name: tiago_1, model: tiago_base, start: pharmacy}
  - {name: tiago_2, model: tiago_base, start: sterile_supply}
  - {name: ridgeback_1, model: ridgeback, start: ward_a}
options:
  traffic_rules: true
  preempt: true
  max_sim_time: 86400
