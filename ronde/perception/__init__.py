"""Perception (paper §2.4, §5): position corrections from beacon sightings, and sonar echoes
the pre-stored map cannot explain, tracked into obstacles and intruders. The composite local
model of §3 (wall segments matched and fused over time) is not built: echoes are compared
with the map's walls and closed doors directly."""
