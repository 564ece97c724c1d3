"""Bundled maps: one directory per map, holding ``floor_plan.yaml`` (vector plan) and/or a ROS
``map.yaml`` + image, and ``stations.yaml``. `sim.maps.map_loader` finds them by directory name."""
