"""The simulation loop, its thread-safe commands, its snapshots, what a run writes, the simulate CLI."""
