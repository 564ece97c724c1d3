"""The fleet's brain: tasks, queues, the task manager and its storage, each robot's state
machine and the traffic-rule geometry. Pure Python plus `transitions`: no Qt, no pybullet."""
