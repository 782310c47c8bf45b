"""The simulated world standing in for the robot: pymunk physics, wheels, encoders, sonars."""
