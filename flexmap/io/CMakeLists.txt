# Every file format the project reads or writes (docs/design.md section 6): the JSON stream and
# cursor, torch.save zips and their pickles, safetensors, the state-dict reader over both, Arrow IPC
# (Feather) tables, flatbuffers and LZ4 frames. No map or dataset knowledge: right after core.
flexmap_area(io TORCH
  SOURCES
    json/json_number.cpp
    json/json_cursor.cpp
    json/json_stream.cpp
    torch_zip.cpp
    pickle_reader.cpp
    safetensors.cpp
    state_dict.cpp
    flatbuffer.cpp
    lz4_frame.cpp
    arrow/arrow_table.cpp
    arrow/arrow_reader.cpp
    arrow/arrow_writer.cpp
  DEPS
    flexmap_core nlohmann_json::nlohmann_json PkgConfig::LZ4 ${CMAKE_DL_LIBS}
)
