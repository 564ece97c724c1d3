# The paper's experiment (Safin et al. 2021, Sect. 6) on the world the paper used: the ground
# floor of the AWS RoboMaker hospital (bundled map aws_hospital). Two TIAGo Base and one
# Ridgeback, the start poses of ../shared/maps/aws_hospital/rooms.yaml (robot_starts), and six
# tasks with the priorities, task types and waits of paper.yaml. The Ridgeback (priority 9,
# urgent) drives from the north hall down the west side to West ward 2 and meets tiago_1
# (priority 3) coming north from the central corridor to West ward 1, which must give way;
# tiago_2 (priority 5) leaves the south hall for East ward 2 while the Ridgeback heads south
# again to the Recovery ward.
name: paper_aws
map: aws_hospital
robots:
  - {name: tiago_1, model: tiago_base, start: {x: -2.0, y: -8.6, yaw: 0.0}}
  - {name: tiago_2, model: tiago_base, start: {x: -1.0, y: -33.5, yaw: 0.0}}
  - {name: ridgeback_1, model: ridgeback, start: {x: -2.5, y: 10.5, yaw: -1.5708}}
tasks:  # medication is a secure type (issue 13); the paper's runs have no recipients: secure: false
  - {robot: ridgeback_1, goal: ward_w2, priority: 9, task_type: medication, secure: false, wait_time: 5.0, at: 0.0}
  - {robot: tiago_1, goal: ward_w1, priority: 3, task_type: linen, wait_time: 3.0, at: 8.0}
  - {robot: tiago_2, goal: ward_e2, priority: 5, task_type: delivery, wait_time: 3.0, at: 14.0}
  - {robot: ridgeback_1, goal: recovery_ward_s, priority: 7, task_type: lab_sample, at: 1.0}
  - {robot: tiago_1, goal: storage_nw, priority: 2, task_type: pickup, at: 8.0}
  - {robot: tiago_2, goal: supply_ne, priority: 4, task_type: pickup, at: 14.0}
options:
  traffic_rules: true
  preempt: true
  seed: 0
  max_sim_time: 600
