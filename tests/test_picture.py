"""The run's picture: the world's boxes and doors as the run left them, and perception's
last composite model shaded by confidence."""

from __future__ import annotations

from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from ronde import wire
from ronde.demo import DEMO_BUILDING
from ronde.picture import model_artist, world_artists
from ronde.places.draw import CLOSED_DOOR_COLOUR
from ronde.places.load import load_network

DEMO = load_network(DEMO_BUILDING)


def test_boxes_and_doors_are_drawn_as_the_run_left_them() -> None:
    """d-vision closed then opened again (as the map has it: nothing drawn over the map's),
    d-robotics closed; one box, however many times its event was heard."""
    events = [
        wire.SimEvent(t=1.0, kind="door", detail={"door": "d-vision", "open": False}),
        wire.SimEvent(t=2.0, kind="door", detail={"door": "d-robotics", "open": False}),
        wire.SimEvent(t=3.0, kind="door", detail={"door": "d-vision", "open": True}),
        wire.SimEvent(t=0.0, kind="box", detail={"x": 20.0, "y": 8.0, "width": 0.6, "height": 0.4}),
        wire.SimEvent(t=0.0, kind="box", detail={"x": 20.0, "y": 8.0, "width": 0.6, "height": 0.4}),
    ]
    ax = Figure().add_subplot()
    artists = world_artists(ax, DEMO, events)
    labelled = [a for a in artists if a.get_label() == "d-robotics closed in the run"]
    assert len(labelled) == 1 and to_rgba(labelled[0].get_color()) == to_rgba(CLOSED_DOOR_COLOUR)
    assert not [a for a in artists if "d-vision" in str(a.get_label())]
    (box,) = [a for a in artists if isinstance(a, Rectangle)]
    assert box.get_xy() == (20.0 - 0.3, 8.0 - 0.2) and box.get_width() == 0.6


def test_the_model_is_shaded_by_confidence() -> None:
    def segment(i: int, confidence: int) -> wire.ModelSegment:
        y = float(i)
        cov = [[1e-4, 0.0], [0.0, 1e-4]]
        return wire.ModelSegment(
            id=i,
            c=(0.0, y),
            rho=0.0,
            alpha=1.57,
            cov=cov,
            a=(0.0, y),
            b=(1.0, y),
            confidence=confidence,
        )

    model = wire.PerceptionModel(t=12.0, segments=[segment(1, 1), segment(2, 5)])
    lines = model_artist(Figure().add_subplot(), "r1", model)
    weak, strong = lines.get_colors()
    assert sum(strong[:3]) < sum(weak[:3])  # darker
    assert len(lines.get_segments()) == 2 and lines.get_label() == "r1 model at 12 s"
