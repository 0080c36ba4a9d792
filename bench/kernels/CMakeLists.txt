fge_add_benchmark(fge_kernels_bench SOURCES kernels_bench.cpp LIBS fge_kernels PkgConfig::FFTW3 fge_opencv)
