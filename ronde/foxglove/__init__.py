"""ronde in Foxglove: the bus traffic as Foxglove's well-known messages (`scene`), in a
run's recording (`ronde.recording`) and on a live Foxglove WebSocket (`node`)."""
