"""The task level (paper §2.1, §2.2): the supervisor that flies a planned mission, its CLIPS
rule base and its behaviours."""
