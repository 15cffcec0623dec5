"""Circular orbit and the panel's top-bottom temperature difference over the orbit."""
