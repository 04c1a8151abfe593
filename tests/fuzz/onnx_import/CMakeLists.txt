# Fuzzes the ONNX importer (untrusted model files). Seeds: corpus/ (see corpus/README).
if(TARGET dog_core_engine_base)
  dog_fuzzer(fuzz_onnx_import fuzz_onnx_import.cc ${CMAKE_CURRENT_SOURCE_DIR}/corpus
             LIBS dog_core_engine_base)
endif()
