"""The embedded world the robots live in: maps, planning, robot models, pybullet physics, lidar,
the simulation loop, scenarios, metrics and the headless CLI. No Qt here."""
