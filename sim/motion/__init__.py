"""How one robot moves: global planning on the grid, path following, local obstacle handling from
its scans, and the navigator that holds them together."""
