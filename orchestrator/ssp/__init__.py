"""SSP 1.0 archives: the format (names, namespaces, texts), export of a scenario, parsing of
an archive, and loading it as a run plan (the same plan a scenario file gives)."""
