"""Place networks: the building model, its YAML loader and JSON Schema, graph, regions and
drawing."""
