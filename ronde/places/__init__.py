"""Place networks: the building model, its YAML loader, graph, planner and bundled buildings."""
