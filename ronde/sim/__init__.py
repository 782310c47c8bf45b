"""The simulated world standing in for the robot: pymunk physics, wheels, encoders, the
sonar ring and the beacon sensor, and a world script's doors, boxes and intruders."""
