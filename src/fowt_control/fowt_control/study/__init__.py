"""Studies: grids of runs (sea states x headings x wind x controllers x models x seeds)
run in-process, on a local process pool or on a Dask cluster, into Parquet tables.
ROS-free."""

from .execute import dask_cluster, in_process, local_cluster, process_pool, run_study
from .spec import StudyError, expand, load_study

__all__ = ["load_study", "expand", "StudyError", "run_study", "in_process", "process_pool",
           "dask_cluster", "local_cluster"]
