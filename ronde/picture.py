"""The picture of a run: the map, the world's boxes and doors as the run left them, true
and estimated trajectories, covariance ellipses, perception's last composite model shaded
by confidence, alarms, percepts and intruders, and each task's verdict.

Most of the time of drawing it goes to the map's text. A RunPicture draws and renders the
map ahead, while the run flies; once the run is over only its own lines, marks, legend and
title are drawn over the map's pixels.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import EllipseCollection, LineCollection
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle
from PIL import Image

from ronde.perception.model import MAX_CONFIDENCE
from ronde.places.draw import CLOSED_DOOR_COLOUR, DPI, OPEN_DOOR_COLOUR, draw_map, figure_size
from ronde.places.model import PlaceNetwork
from ronde.run import RobotLog, RunResult, RunSpec
from ronde.scoring import Verdict
from ronde.wire import PerceptionModel, Pose, SimEvent

SIGMAS = 2.0  # ellipses at two standard deviations
COLOURS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd")
MARGINS = (0.7, 1.9, 0.6, 0.15)  # in: left, right (the legend), bottom, top (above the title)
TITLE_LINE = 0.16  # in: one line of the title
PNG_LEVEL = 1  # zlib's fastest: half the time of its default for a fifth more bytes
MODEL_COLOURS = colormaps["Purples"]  # a model segment's shade: its confidence, 0..5
BOX_COLOUR = "#8c6d46"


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
        events = [e for robot in result.spec.robots for e in result.logs[robot.name].sim_events]
        artists = world_artists(ax, result.spec.network, events)
        lines = []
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


def world_artists(ax: Axes, network: PlaceNetwork, events: list[SimEvent]) -> list[Artist]:
    """The boxes that appeared and the doors whose state changed during the run, as they
    were at its end (from the sim's "box" and "door" events)."""
    artists: list[Artist] = []
    final = {str(e.detail["door"]): bool(e.detail["open"]) for e in events if e.kind == "door"}
    for name, open_ in final.items():
        door = network.doors.get(name)
        if door is None or door.open == open_:
            continue
        (x0, y0), (x1, y1) = door.segment
        artists += ax.plot([x0, x1], [y0, y1], color="white", linewidth=3.5, zorder=4)
        artists += ax.plot(
            [x0, x1],
            [y0, y1],
            color=OPEN_DOOR_COLOUR if open_ else CLOSED_DOOR_COLOUR,
            linestyle=(0, (2, 1.5)) if open_ else "-",
            linewidth=3.0,
            zorder=4,
            label=f"{name} {'opened' if open_ else 'closed'} in the run",
        )
    boxes = {
        tuple(float(e.detail[k]) for k in ("x", "y", "width", "height"))
        for e in events
        if e.kind == "box"
    }
    for i, (x, y, width, height) in enumerate(sorted(boxes)):
        box = Rectangle(
            (x - width / 2, y - height / 2),
            width,
            height,
            facecolor=BOX_COLOUR,
            edgecolor="black",
            linewidth=0.6,
            zorder=5,
            label=None if i else "box",
        )
        artists.append(ax.add_patch(box))
    return artists


def model_artist(ax: Axes, name: str, model: PerceptionModel) -> LineCollection:
    """The model's segments, darker the more confident."""
    shades = [MODEL_COLOURS(0.3 + 0.7 * s.confidence / MAX_CONFIDENCE) for s in model.segments]
    lines = LineCollection(
        [[s.a, s.b] for s in model.segments],
        colors=shades,
        linewidths=2.5,
        zorder=7,
        label=f"{name} model at {model.t:.0f} s",
    )
    return ax.add_collection(lines, autolim=False)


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
    if log.model is not None and log.model.segments:
        artists.append(model_artist(ax, name, log.model))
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
