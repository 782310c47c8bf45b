"""One axis of the inner control loop (§4.3): the HOLD / ACCEL / DECCEL / MOVE machine.

The vehicle controller runs two of these, one for translation (metres) and one for
rotation (radians). Each cycle it is given the displacement measured by odometry and
returns the speed to command for the next cycle. A move or turn resets the accumulated
displacement s and sets the commanded distance d (signed), speed v and acceleration a:

- ACCEL ramps the commanded speed toward v by a per second; MOVE holds v;
- DECCEL follows the braking curve that comes to rest exactly at d;
- HOLD servoes s to its target with a proportional law bounded by v and a — after a
  move the target is d, after a stop the place where the robot came to rest.
"""

from __future__ import annotations

import math

HOLD = "HOLD"
ACCEL = "ACCEL"
DECCEL = "DECCEL"
MOVE = "MOVE"

HOLD_GAIN_PER_CYCLE = 0.25  # critically damped even with one cycle of actuator delay


class Profile:
    """The four-state machine of one axis; `state` is one of HOLD, ACCEL, DECCEL, MOVE."""

    def __init__(self, cycle: float, tolerance: float, speed: float, accel: float) -> None:
        """`tolerance` is how close to d counts as arrived, in the axis' unit."""
        self.cycle = cycle
        self.gain = HOLD_GAIN_PER_CYCLE / cycle  # 1/s, proportional gain of HOLD
        self.tolerance = tolerance
        self.speed_tolerance = 2 * self.gain * tolerance  # the servo's speed at twice the tolerance
        self.state = HOLD
        self.s = 0.0  # accumulated displacement since the last command
        self.target = 0.0  # d while moving, the held displacement in HOLD
        self.speed = speed  # v > 0
        self.accel = accel  # a > 0
        self.order = 0.0  # the speed commanded last cycle
        self.stopping = False

    def command(self, d: float, speed: float, accel: float) -> None:
        """Move or turn (§4.2): reset s, then go at most d at speed v with acceleration a."""
        self.s = 0.0
        self.target = d
        self.speed = speed
        self.accel = accel
        self.stopping = False
        self.state = ACCEL if abs(d) > self.tolerance else HOLD

    def stop(self) -> None:
        """Stop (§4.2): reset s, decelerate at a, then hold where the robot came to rest."""
        self.s = 0.0
        self.target = 0.0
        self.stopping = True
        self.state = DECCEL

    def braking_speed(self, remaining: float) -> float:
        """The speed from which braking at a, ending in the HOLD servo, stops after `remaining`.

        v = sqrt(2 a r + (a/g)^2) - a/g: sqrt(2 a r) far from d, g r near it; the
        deceleration never exceeds a.
        """
        if remaining <= 0.0:
            return 0.0
        knee = self.accel / self.gain
        return math.sqrt(2 * self.accel * remaining + knee * knee) - knee

    def step(self, ds: float, speed: float) -> float:
        """One cycle: add the measured displacement ds, given the measured speed; the order."""
        self.s += ds
        if self.state == HOLD:
            order = self._hold()
        elif self.stopping:
            order = self._stop(speed)
        else:
            order = self._travel(speed)
        self.order = order
        return order

    def _hold(self) -> float:
        """Servo s to the target; within half the tolerance it rests, so that encoder
        quantization cannot sustain a one-count limit cycle."""
        error = self.target - self.s
        if abs(error) <= self.tolerance / 2:
            error = 0.0
        wanted = math.copysign(min(self.speed, self.braking_speed(abs(error))), error)
        step = self.accel * self.cycle
        return min(max(wanted, self.order - step), self.order + step)

    def _stop(self, speed: float) -> float:
        order = math.copysign(max(abs(self.order) - self.accel * self.cycle, 0.0), self.order)
        if order == 0.0 and abs(speed) <= self.speed_tolerance:
            self.state = HOLD
            self.target = self.s
            self.stopping = False
        return order

    def _travel(self, speed: float) -> float:
        sign = math.copysign(1.0, self.target)
        remaining = sign * (self.target - self.s)
        along = sign * self.order  # last order along the direction of travel
        step = self.accel * self.cycle
        ramp = min(along + step, self.speed)
        brake = self.braking_speed(remaining)
        if self.state == DECCEL or brake < ramp:
            self.state = DECCEL
            along = max(min(ramp, brake), along - step)
            if remaining <= self.tolerance and abs(speed) <= self.speed_tolerance:
                self.state = HOLD
        else:
            along = ramp
            self.state = MOVE if along >= self.speed else ACCEL
        return sign * along
