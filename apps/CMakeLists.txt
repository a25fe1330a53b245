foreach(app flexmap_env flexmap_synth)
  flexmap_executable(${app} ${app}.cpp)
endforeach()
# The apps that run the model include libtorch: they share the precompiled header.
foreach(app flexmap_train flexmap_eval flexmap_export flexmap_infer flexmap_bench flexmap_prepare)
  flexmap_executable(${app} TORCH ${app}.cpp)
endforeach()
