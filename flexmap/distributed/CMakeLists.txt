# Multi-process training and evaluation on libtorch's c10d (docs/distributed.md): the launcher's
# environment, the process group (Gloo on the CPU, NCCL on CUDA), gradient buckets, the local
# launcher. No area knowledge: it sits right after core in the layer order.
flexmap_area(distributed TORCH
  SOURCES
    environment.cpp
    communicator.cpp
    gradient_buckets.cpp
    store_server.cpp
    launcher.cpp
  DEPS
    flexmap_core spdlog::spdlog
)
# NCCL: a CUDA libtorch whose headers include ProcessGroupNCCL.hpp and a findable nccl.h. OFF here
# (Debian's libtorch is CPU-only); -DFLEXMAP_WITH_NCCL=ON on a CUDA host.
option(FLEXMAP_WITH_NCCL "Build the NCCL process group (CUDA libtorch with NCCL headers)" OFF)
if(FLEXMAP_WITH_NCCL)
  if(NOT C10_CUDA_LIBRARY)
    message(FATAL_ERROR "FLEXMAP_WITH_NCCL needs a CUDA build of libtorch (libc10_cuda not found)")
  endif()
  find_path(FLEXMAP_NCCL_INCLUDE nccl.h HINTS $ENV{NCCL_HOME}/include /usr/local/cuda/include)
  find_library(FLEXMAP_NCCL_LIBRARY nccl HINTS $ENV{NCCL_HOME}/lib /usr/local/cuda/lib64)
  if(NOT FLEXMAP_NCCL_INCLUDE)
    message(FATAL_ERROR "FLEXMAP_WITH_NCCL: nccl.h not found (set NCCL_HOME)")
  endif()
  target_include_directories(flexmap_distributed PRIVATE ${FLEXMAP_NCCL_INCLUDE})
  target_compile_definitions(flexmap_distributed PRIVATE FLEXMAP_WITH_NCCL=1)
  if(FLEXMAP_NCCL_LIBRARY)
    target_link_libraries(flexmap_distributed PUBLIC ${FLEXMAP_NCCL_LIBRARY})
  endif()
endif()
