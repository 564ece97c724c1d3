"""A scenario file and the world it resolves to against its map."""
