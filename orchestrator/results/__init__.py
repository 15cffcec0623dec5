"""Results: what a simulation produced and the figures summary.json reports of it, the
files it writes (time series, fields, histories, tables) and the figures in the paper's
style."""
