fge_add_benchmark(fge_raycast_sensor_bench
  SOURCES sensor_benchmark.cpp
  LIBS fge_raycast_sensor embree Threads::Threads)
