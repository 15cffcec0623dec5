"""One run assembly: the run plan made once from a scenario file (or, by ``ssp``, from an
archive), the system loaded once and simulated, the statics, sweeps, our FMUs built, and the
one folder protocol that runs a plan into its results folder."""
