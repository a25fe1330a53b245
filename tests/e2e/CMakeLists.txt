flexmap_test(e2e TORCH test_apps.cpp test_reliability.cpp test_distributed.cpp)
add_dependencies(test_e2e flexmap_env flexmap_train flexmap_eval flexmap_export flexmap_infer flexmap_bench flexmap_synth flexmap_prepare
                 bench_model bench_train bench_vggt bench_eval bench_synthetic bench_av2 bench_nuscenes bench_nuscenes_gen
                 bench_dist)
target_compile_definitions(test_e2e PRIVATE FLEXMAP_APP_DIR="$<TARGET_FILE_DIR:flexmap_train>"
                                            FLEXMAP_BENCH_DIR="$<TARGET_FILE_DIR:bench_model>")
