"""Verdicts of a run's tasks, judged on ground truth (docs/design.md §1.3: truth is for
scoring only).

- be at P during T: the robot's true position inside P's radius for all of T;
- survey R during T: every place of R visited (inside its radius) within T;
- signal X within R during T: every scripted X inside R's area during T signalled by an
  alarm within `SIGNAL_DELAY` of the robot's sonar first hearing it there (an X the robot
  never hears cannot be signalled, and is not asked to be), and no alarm for R further
  than `SIGNAL_DELAY` from any time an X was there.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from ronde.missions.taskfile import Mission, Task, TaskKind
from ronde.missions.times import format_time
from ronde.places.model import PlaceNetwork
from ronde.places.regions import in_region
from ronde.wire import Alarm, SimEvent, Truth

SIGNAL_DELAY = 2.0  # s


@dataclass(frozen=True)
class Verdict:
    task: str
    kind: str
    text: str
    success: bool
    detail: str
    numbers: dict[str, float] = field(default_factory=dict)


def _window(truths: list[Truth], task: Task) -> list[Truth]:
    return [s for s in truths if task.window.start - 1e-9 <= s.t <= task.window.end + 1e-9]


def _covers(samples: list[Truth], task: Task, dt: float) -> bool:
    """Whether the samples span the whole window (the run lasted long enough)."""
    return (
        bool(samples)
        and samples[0].t <= task.window.start + dt
        and (samples[-1].t >= task.window.end - dt)
    )


def _be_at(network: PlaceNetwork, truths: list[Truth], task: Task, dt: float) -> Verdict:
    place = network.places[task.place or ""]
    samples = _window(truths, task)
    if not _covers(samples, task, dt):
        return Verdict(task.id, task.kind, task.text, False, "the run ended before the window")
    distances = [math.hypot(s.x - place.x, s.y - place.y) for s in samples]
    outside = [s.t for s, d in zip(samples, distances, strict=True) if d > place.radius]
    numbers = {"max_distance": max(distances), "radius": place.radius}
    if outside:
        detail = (
            f"outside {task.place}'s {place.radius:g} m from {format_time(outside[0])} "
            f"({len(outside)} of {len(samples)} samples), at most {max(distances):.2f} m away"
        )
        return Verdict(task.id, task.kind, task.text, False, detail, numbers)
    detail = f"inside {task.place} all window, at most {max(distances):.2f} m from its centre"
    return Verdict(task.id, task.kind, task.text, True, detail, numbers)


def _survey(network: PlaceNetwork, truths: list[Truth], task: Task) -> Verdict:
    samples = _window(truths, task)
    missed, visits = [], {}
    for name in network.regions[task.region or ""]:
        place = network.places[name]
        inside = (s.t for s in samples if math.hypot(s.x - place.x, s.y - place.y) <= place.radius)
        first = next(inside, None)
        if first is not None:
            visits[name] = first
        else:
            missed.append(name)
    if missed:
        detail = f"not visited within the window: {', '.join(missed)}"
        return Verdict(task.id, task.kind, task.text, False, detail)
    by_time = sorted(visits.items(), key=lambda visit: visit[1])
    order = ", ".join(f"{name} {format_time(t)}" for name, t in by_time)
    return Verdict(task.id, task.kind, task.text, True, f"visited {order}")


def _signal(
    network: PlaceNetwork, events: list[SimEvent], alarms: list[Alarm], task: Task
) -> Verdict:
    region = task.region or ""
    window = task.window
    inside: dict[str, list[float]] = {}
    heard: dict[str, float] = {}  # when the robot first heard each X inside R
    for event in events:
        if event.kind != task.event or event.detail.get("state") == "leave":
            continue
        x, y = float(event.detail.get("x", math.nan)), float(event.detail.get("y", math.nan))
        if window.start <= event.t <= window.end and in_region(network, region, (x, y)):
            name = str(event.detail.get("name", ""))
            inside.setdefault(name, []).append(event.t)
            if event.detail.get("heard") and name not in heard:
                heard[name] = event.t
    ours = [a for a in alarms if a.event == task.event and a.region == region]
    late = []
    delays = {}
    for name, first in heard.items():
        signalled = [a.t - first for a in ours if first - 1e-9 <= a.t <= first + SIGNAL_DELAY]
        earlier = [a for a in ours if inside[name][0] - 1e-9 <= a.t < first]
        if signalled or earlier:
            delays[name] = min(signalled) if signalled else 0.0
        else:
            late.append(name)
    present = sorted(t for times in inside.values() for t in times)
    false = [
        a
        for a in ours
        if window.start <= a.t <= window.end
        and not any(abs(a.t - t) <= SIGNAL_DELAY for t in present)
    ]
    problems = []
    if late:
        problems.append(f"not signalled within {SIGNAL_DELAY:g} s: {', '.join(sorted(late))}")
    if false:
        problems.append(f"{len(false)} false alarm(s), first at {format_time(false[0].t)}")
    if problems:
        return Verdict(task.id, task.kind, task.text, False, "; ".join(problems))
    if not heard:
        unheard = f" ({', '.join(sorted(inside))} never heard)" if inside else ""
        detail = f"no {task.event} heard in {region} during the window, and no alarm{unheard}"
    else:
        detail = ", ".join(
            f"{n} signalled {d:.2f} s after first heard" for n, d in sorted(delays.items())
        )
    numbers = {"delay_max": max(delays.values(), default=0.0)}
    return Verdict(task.id, task.kind, task.text, True, detail, numbers)


def judge(
    network: PlaceNetwork,
    mission: Mission,
    truths: list[Truth],
    events: list[SimEvent],
    alarms: list[Alarm],
    dt: float = 0.08,
    cancelled: Mapping[str, float] | None = None,
) -> list[Verdict]:
    """Every task's verdict, in mission order; a task a user cancelled (id: when) fails."""
    verdicts = []
    for task in mission.tasks:
        if cancelled and task.id in cancelled:
            detail = f"cancelled at {format_time(cancelled[task.id])}"
            verdicts.append(Verdict(task.id, task.kind, task.text, False, detail))
        elif task.kind == TaskKind.be_at:
            verdicts.append(_be_at(network, truths, task, dt))
        elif task.kind == TaskKind.survey:
            verdicts.append(_survey(network, truths, task))
        else:
            verdicts.append(_signal(network, events, alarms, task))
    return verdicts
