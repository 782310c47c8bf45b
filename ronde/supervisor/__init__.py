"""The task level (paper §2.1, §2.2): missions, their tasks and the supervisor that runs them."""
