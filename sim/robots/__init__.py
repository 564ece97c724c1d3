"""Robot models: drive, footprint, speed limits and lidar of each bundled robot."""
