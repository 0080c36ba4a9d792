fge_add_benchmark(fge_datasets_bench
  SOURCES datasets_benchmark.cpp
  LIBS fge_datasets)
# Issue 11: the front end's added time and the segmentation's purity and recall (one run).
fge_add_benchmark(fge_front_end_bench
  SOURCES front_end_benchmark.cpp
  LIBS fge_analysis)
