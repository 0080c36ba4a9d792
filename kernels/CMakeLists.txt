# fge_kernels: the interchangeable count kernels (one file each) and the registry by name.
# Knows nothing of Embree, physics or files.
add_library(fge_kernels
  src/kernel.cpp
  src/registry.cpp
  src/window.cpp
  src/naive.cpp
  src/fft.cpp
  src/bitand.cpp
  src/integral.cpp
)
target_include_directories(fge_kernels PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                       PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(fge_kernels PUBLIC fge_core PRIVATE PkgConfig::FFTW3 Threads::Threads)
