"""The standard vehicle controller (paper §4): commands, state machines, odometry."""
