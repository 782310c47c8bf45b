"""The picture of a run: the map, true and estimated trajectories, covariance ellipses,
alarms, percepts and intruders, and each task's verdict.

Most of the time of drawing it goes to the map's text. A RunPicture draws and renders the
map ahead, while the run flies; once the run is over only its own lines, marks, legend and
title are drawn over the map's pixels.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import EllipseCollection
from matplotlib.figure import Figure
from PIL import Image

from ronde.places.draw import DPI, draw_map, figure_size
from ronde.run import RobotLog, RunResult, RunSpec
from ronde.scoring import Verdict
from ronde.wire import Pose

SIGMAS = 2.0  # ellipses at two standard deviations
COLOURS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd")
MARGINS = (0.7, 1.9, 0.6, 0.15)  # in: left, right (the legend), bottom, top (above the title)
TITLE_LINE = 0.16  # in: one line of the title
PNG_LEVEL = 1  # zlib's fastest: half the time of its default for a fifth more bytes


def covariance_ellipses(poses: list[Pose], colour: str, ax: Axes) -> EllipseCollection:
    """The 2-sigma ellipses of the poses' position covariances, as one artist."""
    widths, heights, angles = [], [], []
    for pose in poses:
        values, vectors = np.linalg.eigh(np.array(pose.cov)[:2, :2])
        values = np.clip(values, 0.0, None)
        angles.append(math.degrees(math.atan2(vectors[1, 1], vectors[0, 1])))
        widths.append(2 * SIGMAS * math.sqrt(values[1]))
        heights.append(2 * SIGMAS * math.sqrt(values[0]))
    return EllipseCollection(
        widths,
        heights,
        angles,
        units="xy",
        offsets=[(pose.x, pose.y) for pose in poses],
        offset_transform=ax.transData,
        facecolors="none",
        edgecolors=colour,
        linewidths=0.8,
        alpha=0.8,
        zorder=6,
    )


class RunPicture:
    """The picture of a run of `spec`, its map drawn and rendered: `save` adds the run."""

    def __init__(self, spec: RunSpec) -> None:
        network = spec.network
        self.title_lines = 1 + sum(len(robot.mission.tasks) for robot in spec.robots)
        width, height = figure_size(network)
        height += TITLE_LINE * self.title_lines
        self.figure = Figure(figsize=(width, height), dpi=DPI)
        self.canvas = FigureCanvasAgg(self.figure)
        left, right, bottom, top = MARGINS
        self.figure.subplots_adjust(
            left=left / width,
            right=1 - right / width,
            bottom=bottom / height,
            top=1 - (top + TITLE_LINE * self.title_lines) / height,
        )
        self.ax = self.figure.add_subplot()
        draw_map(self.ax, network)
        self.ax.set_title("")  # the map's centred title: the run's, on the left, names it
        self.canvas.draw()

    def save(self, result: RunResult, judged: dict[str, list[Verdict]], out: Path) -> None:
        """Draw the run over the map and save the picture as a PNG at `out` (once)."""
        ax = self.ax
        artists, lines = [], []
        for i, robot in enumerate(result.spec.robots):
            colour = COLOURS[i % len(COLOURS)]
            artists += _robot_artists(ax, robot.name, result.logs[robot.name], colour)
            for v in judged[robot.name]:
                mark = "ok" if v.success else "FAILED"
                lines.append(f"{robot.name} {v.task} {mark}: {v.text.split('#')[0].strip()}")
        if ax.get_legend_handles_labels()[0]:
            legend = ax.legend(loc="lower left", bbox_to_anchor=(1.01, 0.0), fontsize=7)
            legend.set_frame_on(False)
            artists.append(legend)
        title = f"{result.spec.network.name}: run of seed {result.spec.seed}\n" + "\n".join(lines)
        artists.append(ax.set_title(title, fontsize=8, loc="left"))
        for artist in artists:
            ax.draw_artist(artist)
        out.parent.mkdir(parents=True, exist_ok=True)
        width, height = self.canvas.get_width_height()
        image = Image.frombuffer("RGBA", (width, height), self.canvas.buffer_rgba())
        image.save(out, format="png", dpi=(DPI, DPI), compress_level=PNG_LEVEL)


def _robot_artists(ax: Axes, name: str, log: RobotLog, colour: str) -> list[Artist]:
    """One robot's true and estimated paths, covariance ellipses, the intruders' walks,
    percepts and alarms, added to `ax`."""
    artists: list[Artist] = []
    poses = [p for p in log.poses if p.t > 0]  # from the first tick: the vehicle is placed
    if log.truths:
        xs, ys = [s.x for s in log.truths], [s.y for s in log.truths]
        artists += ax.plot(xs, ys, "-", color=colour, linewidth=1.6, label=f"{name} true path")
    if poses:
        xs, ys = [p.x for p in poses], [p.y for p in poses]
        artists += ax.plot(xs, ys, "--", color="black", linewidth=0.9, label=f"{name} estimate")
    shown = [pose for pose in log.ellipses if pose.t > 0]
    if shown:
        artists.append(ax.add_collection(covariance_ellipses(shown, colour, ax), autolim=False))
    intruders: dict[str, list[tuple[float, float]]] = {}
    for event in log.sim_events:
        if event.kind == "intruder" and "x" in event.detail:
            walker = str(event.detail.get("name", "intruder"))
            intruders.setdefault(walker, []).append((event.detail["x"], event.detail["y"]))
    for walker, path in intruders.items():
        xs, ys = [p[0] for p in path], [p[1] for p in path]
        artists += ax.plot(xs, ys, ":", color="#ff7f0e", linewidth=2.0, label=f"intruder {walker}")
    marks = ((log.percepts, "x", "#8c564b", 5, "percepts"), (log.alarms, "*", "red", 12, "alarms"))
    for points, marker, mark_colour, size, label in marks:
        if points:
            xs, ys = [p.x for p in points], [p.y for p in points]
            artists += ax.plot(xs, ys, marker, color=mark_colour, markersize=size, label=label)
    return artists
