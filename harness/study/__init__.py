"""The mass-ratio study: running its cells (resumable, local or Dask), its results folder
and tables, its report and figures."""
