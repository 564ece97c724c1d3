"""The ground floor that fsm and sim both stand on: one-line input errors, the line-aware YAML
loader and its field validators, and the fleet's configuration files (stations, robots, task types)."""
