"""Studies at scale: ``drillrig sweep`` (a study of simulated runs on Dask), batch processing
of run files on the same executor, and the thesis-style report of a set of runs."""
