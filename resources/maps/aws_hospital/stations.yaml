# Stations of the AWS RoboMaker hospital ground floor (the world of Safin et al. 2021, Sect. 5).
# From ../shared/maps/aws_hospital/rooms.yaml: one candidate point per room, each >= 1.0 m from
# the nearest wall and from every Gazebo furniture model missing from the map. Every pair is
# reachable by both robot models (tests/sim/test_doorways.py).
# id, x [m], y [m], yaw [rad] (optional), name (shown in the console).
# parking: where idle robots wait, one spot per robot of the largest soak fleet (8): >= 1 m from walls,
# >= 2.5 m from every station and >= 1.4 m from every station-to-station path (tests/sim/test_parking.py).
stations:
  - {id: reception, x: 1.80, y: 8.00, name: Reception (north hall)}
  - {id: elevator_lobby, x: 1.20, y: 16.00, name: Elevator lobby}
  - {id: storage_nw, x: -8.00, y: 14.50, name: Storage NW}
  - {id: supply_ne, x: 8.00, y: 14.50, name: Supply NE (pharmacy stand-in)}
  - {id: ward_w1, x: -8.50, y: -3.00, name: West ward 1}
  - {id: ward_e1, x: 8.30, y: -2.00, name: East ward 1}
  - {id: ward_w2, x: -8.50, y: -17.00, name: West ward 2}
  - {id: ward_e2, x: 8.30, y: -18.00, name: East ward 2}
  - {id: office_e, x: 1.25, y: -2.50, name: Consulting office}
  - {id: operating_room_e, x: 2.30, y: -17.90, name: Operating room (east)}
  - {id: staff_break_room, x: -8.30, y: -27.00, name: Staff break room}
  - {id: recovery_ward_s, x: 0.00, y: -27.60, name: Recovery ward (south)}
parking:
  - {id: park_north, x: -4.50, y: 19.75, name: Parking north (west of the elevators)}
  - {id: park_west_ward, x: -10.50, y: 1.50, name: Parking west ward 1 (north end)}
  - {id: park_south_hall, x: 11.25, y: -33.75, name: Parking south hall (east end)}
  - {id: park_east_hall, x: 11.40, y: -8.95, name: Parking east hall}
  - {id: park_break_room, x: -10.75, y: -25.75, name: Parking staff break room (north)}
  - {id: park_north_hall_east, x: 7.80, y: 7.75, name: Parking north hall (east end)}
  - {id: park_west_wards, x: -9.25, y: -12.00, name: Parking between the west wards}
  - {id: park_south_hall_west, x: -1.25, y: -33.75, name: Parking south hall (west end)}
