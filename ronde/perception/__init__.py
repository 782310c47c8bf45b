"""Perception: sonar interpretation and the composite local model (paper §2.4, §3)."""
