# Text -> ONNX metadata_props map -> ParseModelDescription (the dog.* keys of
# docs/model-format.md) -> ToMetadataProps round trip. fuzz_onnx_import reaches the metadata only
# behind a valid graph; this target fuzzes the metadata parser directly.
if(TARGET dog_core_engine_base)
  dog_fuzzer(model_metadata_fuzzer model_metadata_fuzzer.cc ${CMAKE_CURRENT_SOURCE_DIR}/corpus
             LIBS dog_core_engine_base)
endif()
