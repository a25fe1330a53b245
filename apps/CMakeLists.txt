foreach(app flexmap_env flexmap_train flexmap_eval flexmap_export flexmap_synth)
  flexmap_executable(${app} ${app}.cpp)
endforeach()
