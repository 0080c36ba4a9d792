fge_add_benchmark(fge_datasets_bench
  SOURCES datasets_benchmark.cpp
  LIBS fge_datasets)
