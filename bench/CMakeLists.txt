flexmap_executable(bench_vggt TORCH bench_vggt.cpp)
flexmap_executable(bench_eval bench_eval.cpp)
flexmap_executable(bench_synthetic bench_synthetic.cpp)
flexmap_executable(bench_model TORCH bench_model.cpp)
