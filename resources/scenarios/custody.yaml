# Chain of custody (issue 13) on the bundled hospital: three secure deliveries, three endings.
# tiago_1 takes medication from the pharmacy to Ward B, where a nurse enters the right PIN: the
# task completes (custody records loaded, awaiting_recipient, authenticated, delivered).
# tiago_2 takes a controlled sample to the laboratory, where three wrong PINs are entered: it drives
# the sample back to where it was loaded and the task ends `returned`, the drawer still locked.
# ridgeback_1 takes medication to Ward C, where nobody comes within custody_timeout_s (60 s): it
# takes the medication back too. PINs are written in quotes; only their salted hashes are stored.
name: custody
map: hospital
robots:
  - {name: tiago_1, model: tiago_base, start: pharmacy}
  - {name: tiago_2, model: tiago_base, start: sterile_supply}
  - {name: ridgeback_1, model: ridgeback, start: ward_a}
tasks:
  - {robot: tiago_1, goal: ward_b, priority: 8, task_type: medication, pin: '2468', wait_time: 3.0, at: 0.0}
  - {robot: tiago_2, goal: lab, priority: 6, task_type: controlled_sample, pin: '9021', wait_time: 3.0, at: 0.0}
  - {robot: ridgeback_1, goal: ward_c, priority: 7, task_type: medication, pin: '5555', at: 0.0}
recipients:
  - {station: ward_b, at: 10.0, pin: '2468', who: nurse_ada}
  - {station: lab, at: 10.0, pin: '1111', who: visitor}
  - {station: lab, at: 12.0, pin: '2222', who: visitor}
  - {station: lab, at: 14.0, pin: '3333', who: visitor}
options:
  traffic_rules: true
  preempt: true
  max_sim_time: 600
  custody_timeout_s: 60
