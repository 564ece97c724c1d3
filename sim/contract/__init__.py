"""The contract between the engine and whoever drives it (the console, the CLI, tests): the commands it
accepts, the snapshots and typed events it hands out, and the engine's Protocol."""
