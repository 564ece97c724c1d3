# Station signs (Safin et al. 2021, Sect. 5): where robots deliver or pick up items.
# id, x [m], y [m], yaw [rad] (optional, 0 = facing east), name (shown in the console).
# parking: where idle robots wait, one spot per robot of the largest soak fleet (8): >= 1 m from walls,
# >= 2.5 m from every station and >= 1.4 m from every station-to-station path (tests/sim/test_parking.py).
stations:
  - {id: reception, x: 5.2, y: 15.0, yaw: 3.14159, name: Reception desk}
  - {id: waiting_area, x: 3.0, y: 11.0, name: Lobby waiting area}
  - {id: admissions, x: 6.0, y: 2.5, name: Admissions office}
  - {id: storage_a, x: 8.5, y: 25.2, name: Storage A}
  - {id: ward_a, x: 16.0, y: 23.5, name: Ward A}
  - {id: ward_b, x: 24.0, y: 23.5, name: Ward B}
  - {id: pharmacy, x: 30.8, y: 23.8, yaw: 0.0, name: Pharmacy counter}
  - {id: ward_c, x: 38.0, y: 23.5, name: Ward C}
  - {id: nurses_station, x: 16.0, y: 14.0, name: Nurses' station}
  - {id: storage_c, x: 24.0, y: 14.0, name: Storage C}
  - {id: sterile_supply, x: 34.0, y: 14.0, name: Sterile supply}
  - {id: ward_f, x: 43.0, y: 14.0, name: Ward F}
  - {id: ward_d, x: 16.0, y: 4.0, name: Ward D}
  - {id: ward_e, x: 24.0, y: 4.0, name: Ward E}
  - {id: lab, x: 32.0, y: 4.0, name: Laboratory}
  - {id: storage_b, x: 39.0, y: 3.5, name: Storage B}
  - {id: break_room, x: 45.0, y: 5.0, name: Staff break room}
parking:
  - {id: park_lobby, x: 2.5, y: 20.5, name: Parking lobby (north-west corner)}
  - {id: park_admissions, x: 10.75, y: 1.5, name: Parking admissions (east end)}
  - {id: park_ward_f, x: 39.75, y: 16.25, name: Parking Ward F (west corner)}
  - {id: park_ward_b, x: 21.50, y: 24.50, name: Parking Ward B (west side)}
  - {id: park_lab, x: 29.10, y: 2.10, name: Parking laboratory (south-west corner)}
  - {id: park_break_room, x: 43.50, y: 1.30, name: Parking staff break room (south side)}
  - {id: park_nurses, x: 18.75, y: 11.75, name: Parking by the nurses' station (east)}
  - {id: park_north_east, x: 46.50, y: 26.65, name: Parking north-east corner}
