"""Scenarios and systems as data, nothing loaded or run: scenario files validated against the
schema, the component registry and its preset systems, the one mapping onto the physics
inputs, and a scenario's system structure (components, connections, parameters)."""
