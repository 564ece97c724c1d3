# One hospital floor in the spirit of the AWS RoboMaker hospital world (Safin et al. 2021, Sect. 5).
# Metres, x east, y north, origin at the lower-left outer corner. See README.md for the rooms.
# Regenerate the exported ROS map after editing: python -m sim.maps.export_hospital_map
name: hospital
description: >-
  Lobby with reception and waiting area at the west end; a north and a south corridor (2.5 m)
  run 36 m east from the lobby, joined in the middle by a 2.5 m cross corridor; wards, pharmacy,
  lab, storage rooms, a staff break room and two staircases open onto them through 1.4 m doors
  (staircase fire doors 1.2 m).
size_m: [48.0, 28.0]
wall_thickness_m: 0.2
outer_wall_thickness_m: 0.3

walls:
  # corridor walls (the y = 10 and y = 18 walls leave the cross corridor open, x 28-30.5)
  - points: [[12.0, 7.5], [48.0, 7.5]]          # south band | south corridor
  - points: [[12.0, 10.0], [28.0, 10.0]]        # south corridor | central band (west)
  - points: [[30.5, 10.0], [48.0, 10.0]]        # south corridor | central band (east)
  - points: [[12.0, 18.0], [28.0, 18.0]]        # central band (west) | north corridor
  - points: [[30.5, 18.0], [48.0, 18.0]]        # central band (east) | north corridor
  - points: [[12.0, 20.5], [48.0, 20.5]]        # north corridor | north band
  # the lobby's east side (corridor mouths y 7.5-10 and 18-20.5 stay open)
  - points: [[12.0, 0.0], [12.0, 7.5]]
  - points: [[12.0, 10.0], [12.0, 18.0]]
  - points: [[12.0, 20.5], [12.0, 28.0]]
  # lobby side rooms
  - points: [[0.0, 23.0], [12.0, 23.0]]         # staircase west + storage A | lobby
  - points: [[5.0, 23.0], [5.0, 28.0]]          # staircase west | storage A
  - points: [[0.0, 5.0], [12.0, 5.0]]           # admissions | lobby
  # north band partitions
  - points: [[20.0, 20.5], [20.0, 28.0]]
  - points: [[28.0, 20.5], [28.0, 28.0]]
  - points: [[34.0, 20.5], [34.0, 28.0]]
  - points: [[42.0, 20.5], [42.0, 28.0]]
  # central band partitions and the cross corridor
  - points: [[20.0, 10.0], [20.0, 18.0]]
  - points: [[28.0, 10.0], [28.0, 18.0]]        # cross corridor west wall
  - points: [[30.5, 10.0], [30.5, 18.0]]        # cross corridor east wall
  - points: [[38.0, 10.0], [38.0, 18.0]]
  # south band partitions
  - points: [[20.0, 0.0], [20.0, 7.5]]
  - points: [[28.0, 0.0], [28.0, 7.5]]
  - points: [[36.0, 0.0], [36.0, 7.5]]
  - points: [[42.0, 0.0], [42.0, 7.5]]

doors:
  - {name: Staircase West door, at: [2.5, 23.0], width_m: 1.2}
  - {name: Storage A door, at: [8.5, 23.0], width_m: 1.4}
  - {name: Admissions door, at: [6.0, 5.0], width_m: 1.4}
  - {name: Ward A door, at: [16.0, 20.5], width_m: 1.4}
  - {name: Ward B door, at: [24.0, 20.5], width_m: 1.4}
  - {name: Pharmacy door, at: [31.0, 20.5], width_m: 1.4}
  - {name: Ward C door, at: [38.0, 20.5], width_m: 1.4}
  - {name: Staircase East door, at: [45.0, 20.5], width_m: 1.2}
  - {name: Nurses' station door, at: [16.0, 18.0], width_m: 1.4}
  - {name: Sterile supply door, at: [34.0, 18.0], width_m: 1.4}
  - {name: Storage C door, at: [24.0, 10.0], width_m: 1.4}
  - {name: Ward F door, at: [43.0, 10.0], width_m: 1.4}
  - {name: Ward D door, at: [16.0, 7.5], width_m: 1.4}
  - {name: Ward E door, at: [24.0, 7.5], width_m: 1.4}
  - {name: Laboratory door, at: [32.0, 7.5], width_m: 1.4}
  - {name: Storage B door, at: [39.0, 7.5], width_m: 1.4}
  - {name: Staff break room door, at: [45.0, 7.5], width_m: 1.4}

rooms:
  - {name: Lobby, kind: lobby, rect: [0.0, 5.0, 12.0, 23.0]}
  - {name: Staircase West, kind: staircase, rect: [0.0, 23.0, 5.0, 28.0]}
  - {name: Storage A, kind: storage, rect: [5.0, 23.0, 12.0, 28.0]}
  - {name: Admissions, kind: office, rect: [0.0, 0.0, 12.0, 5.0]}
  - {name: North Corridor, kind: corridor, rect: [12.0, 18.0, 48.0, 20.5]}
  - {name: South Corridor, kind: corridor, rect: [12.0, 7.5, 48.0, 10.0]}
  - {name: Cross Corridor, kind: corridor, rect: [28.0, 10.0, 30.5, 18.0]}
  - {name: Ward A, kind: ward, rect: [12.0, 20.5, 20.0, 28.0]}
  - {name: Ward B, kind: ward, rect: [20.0, 20.5, 28.0, 28.0]}
  - {name: Pharmacy, kind: pharmacy, rect: [28.0, 20.5, 34.0, 28.0]}
  - {name: Ward C, kind: ward, rect: [34.0, 20.5, 42.0, 28.0]}
  - {name: Staircase East, kind: staircase, rect: [42.0, 20.5, 48.0, 28.0]}
  - {name: Nurses' Station, kind: office, rect: [12.0, 10.0, 20.0, 18.0]}
  - {name: Storage C, kind: storage, rect: [20.0, 10.0, 28.0, 18.0]}
  - {name: Sterile Supply, kind: storage, rect: [30.5, 10.0, 38.0, 18.0]}
  - {name: Ward F, kind: ward, rect: [38.0, 10.0, 48.0, 18.0]}
  - {name: Ward D, kind: ward, rect: [12.0, 0.0, 20.0, 7.5]}
  - {name: Ward E, kind: ward, rect: [20.0, 0.0, 28.0, 7.5]}
  - {name: Laboratory, kind: lab, rect: [28.0, 0.0, 36.0, 7.5]}
  - {name: Storage B, kind: storage, rect: [36.0, 0.0, 42.0, 7.5]}
  - {name: Staff Break Room, kind: break_room, rect: [42.0, 0.0, 48.0, 7.5]}

furniture:
  # lobby: reception desk and two rows of waiting-area chairs
  - {name: reception desk, rect: [3.0, 13.0, 4.0, 17.0]}
  - {name: waiting chairs, rect: [1.0, 7.0, 5.0, 7.5]}
  - {name: waiting chairs, rect: [1.0, 8.5, 5.0, 9.0]}
  # wards: three beds each against the outer wall
  - {name: bed, rect: [13.0, 25.6, 14.0, 27.7]}
  - {name: bed, rect: [15.5, 25.6, 16.5, 27.7]}
  - {name: bed, rect: [18.0, 25.6, 19.0, 27.7]}
  - {name: bed, rect: [21.0, 25.6, 22.0, 27.7]}
  - {name: bed, rect: [23.5, 25.6, 24.5, 27.7]}
  - {name: bed, rect: [26.0, 25.6, 27.0, 27.7]}
  - {name: bed, rect: [35.0, 25.6, 36.0, 27.7]}
  - {name: bed, rect: [37.5, 25.6, 38.5, 27.7]}
  - {name: bed, rect: [40.0, 25.6, 41.0, 27.7]}
  - {name: bed, rect: [13.0, 0.3, 14.0, 2.4]}
  - {name: bed, rect: [18.0, 0.3, 19.0, 2.4]}
  - {name: bed, rect: [21.0, 0.3, 22.0, 2.4]}
  - {name: bed, rect: [26.0, 0.3, 27.0, 2.4]}
  - {name: bed, rect: [46.6, 11.0, 47.7, 13.1]}
  - {name: bed, rect: [46.6, 14.9, 47.7, 17.0]}
  # pharmacy shelves and counter, lab benches, storage shelves, break-room table
  - {name: pharmacy shelf, rect: [28.1, 26.8, 33.9, 27.7]}
  - {name: pharmacy counter, rect: [32.4, 22.5, 33.2, 25.0]}
  - {name: lab bench, rect: [29.0, 0.3, 35.0, 1.1]}
  - {name: lab bench, rect: [34.2, 3.0, 35.0, 6.0]}
  - {name: shelf, rect: [36.1, 0.3, 41.9, 1.1]}
  - {name: shelf, rect: [20.1, 16.9, 27.9, 17.9]}
  - {name: shelf, rect: [5.1, 27.0, 11.9, 27.7]}
  - {name: break-room table, rect: [44.5, 2.0, 46.5, 3.2]}
  - {name: nurses' desk, rect: [13.0, 11.0, 15.0, 12.0]}
