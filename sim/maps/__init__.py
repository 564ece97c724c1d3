"""Maps: the occupancy grid, ROS map_server files, the vector floor plan, bundled-map loading and
the wall rectangles that become static collision bodies."""
