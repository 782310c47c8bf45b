"""The picture of a run: the map, true and estimated trajectories, covariance ellipses,
alarms, percepts and intruders, and each task's verdict."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Ellipse

from ronde.places.draw import DPI, draw_map, figure_size
from ronde.run import RunResult
from ronde.scoring import Verdict
from ronde.wire import Pose

ELLIPSE_EVERY = 5.0  # s of sim time between covariance ellipses
SIGMAS = 2.0  # ellipses at two standard deviations
COLOURS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd")


def covariance_ellipse(pose: Pose, colour: str) -> Ellipse:
    """The 2-sigma ellipse of the pose's position covariance."""
    cov = np.array(pose.cov)[:2, :2]
    values, vectors = np.linalg.eigh(cov)
    values = np.clip(values, 0.0, None)
    angle = math.degrees(math.atan2(vectors[1, 1], vectors[0, 1]))
    width, height = 2 * SIGMAS * math.sqrt(values[1]), 2 * SIGMAS * math.sqrt(values[0])
    return Ellipse(
        (pose.x, pose.y),
        width,
        height,
        angle=angle,
        fill=False,
        color=colour,
        linewidth=0.8,
        alpha=0.8,
        zorder=6,
    )


def draw_run(result: RunResult, judged: dict[str, list[Verdict]], out: Path) -> None:
    network = result.spec.network
    figure = Figure(figsize=figure_size(network), dpi=DPI)
    FigureCanvasAgg(figure)
    ax = figure.add_subplot()
    draw_map(ax, network)
    lines = []
    for i, robot in enumerate(result.spec.robots):
        log, colour = result.logs[robot.name], COLOURS[i % len(COLOURS)]
        poses = [p for p in log.poses if p.t > 0]  # from the first tick: the vehicle is placed
        if log.truths:
            ax.plot(
                [s.x for s in log.truths],
                [s.y for s in log.truths],
                "-",
                color=colour,
                linewidth=1.6,
                zorder=7,
                label=f"{robot.name} true path",
            )
        if poses:
            ax.plot(
                [p.x for p in poses],
                [p.y for p in poses],
                "--",
                color="black",
                linewidth=0.9,
                zorder=8,
                label=f"{robot.name} estimate",
            )
        next_t = 0.0
        for pose in poses:
            if pose.t >= next_t:
                ax.add_patch(covariance_ellipse(pose, colour))
                next_t = pose.t + ELLIPSE_EVERY
        intruders: dict[str, list[tuple[float, float]]] = {}
        for event in log.sim_events:
            if event.kind == "intruder" and "x" in event.detail:
                name = str(event.detail.get("name", "intruder"))
                intruders.setdefault(name, []).append((event.detail["x"], event.detail["y"]))
        for name, path in intruders.items():
            ax.plot(
                [p[0] for p in path],
                [p[1] for p in path],
                ":",
                color="#ff7f0e",
                linewidth=2.0,
                zorder=7,
                label=f"intruder {name}",
            )
        marks = ((log.percepts, "x", "#8c564b", 5, 9, "percepts"),)
        marks += ((log.alarms, "*", "red", 12, 10, "alarms"),)
        for points, marker, colour, size, zorder, label in marks:
            if points:
                xs, ys = [p.x for p in points], [p.y for p in points]
                ax.plot(xs, ys, marker, color=colour, markersize=size, zorder=zorder, label=label)
        for v in judged[robot.name]:
            mark = "ok" if v.success else "FAILED"
            lines.append(f"{robot.name} {v.task} {mark}: {v.text.split('#')[0].strip()}")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="lower left", bbox_to_anchor=(1.01, 0.0), fontsize=7, frameon=False)
    ax.set_title("")  # the map's centred title: the run's, on the left, names the building
    ax.set_title(
        f"{network.name}: run of seed {result.spec.seed}\n" + "\n".join(lines),
        fontsize=8,
        loc="left",
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out, dpi=DPI, bbox_inches="tight")
