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
  src/fast.cpp
  src/fast_isa_scalar.cpp
  src/auto.cpp
)
target_include_directories(fge_kernels PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                       PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(fge_kernels PUBLIC fge_core PRIVATE PkgConfig::FFTW3 Threads::Threads)

# Wider SIMD only behind run-time dispatch: these files alone get the flags, and fast.cpp calls
# them only when __builtin_cpu_supports says the CPU has the instructions.
if(FGE_SIMD_DISPATCH AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  target_sources(fge_kernels PRIVATE src/fast_isa_avx2.cpp src/fast_isa_avx512.cpp)
  set_source_files_properties(src/fast_isa_avx2.cpp PROPERTIES
    COMPILE_OPTIONS "-mavx2;-mbmi;-mbmi2;-mpopcnt")
  set_source_files_properties(src/fast_isa_avx512.cpp PROPERTIES
    COMPILE_OPTIONS "-mavx512f;-mavx512bw;-mavx512vl;-mavx512dq;-mbmi;-mbmi2;-mpopcnt;-mprefer-vector-width=512")
  target_compile_definitions(fge_kernels PRIVATE FGE_HAVE_AVX2 FGE_HAVE_AVX512)
endif()
