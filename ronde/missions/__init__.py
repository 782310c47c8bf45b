"""Missions (paper §2.2): task files, their times, and the advance plan that decomposes them
into subgoals over a place network."""
