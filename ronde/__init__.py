"""ronde: a mission supervisor for indoor surveillance robots, after Crowley (1995)."""

__version__ = "0.1.0"
