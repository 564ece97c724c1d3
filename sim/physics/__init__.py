"""The pybullet DIRECT world: walls and robot bodies, velocity-driven steps, contacts, lidar rays."""
