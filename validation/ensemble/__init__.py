"""Record ensembles on Dask: a study's configuration, the task a worker runs, the runner and its dataset."""
