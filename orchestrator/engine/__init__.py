"""The distributed engine: a sweep's or an ensemble's points mapped serially or on Dask (an
embedded LocalCluster or a scheduler), and the progress bars of runs and of points."""
