# RecordParser over arbitrary bytes: must never crash, and must keep its documented invariants.
dog_fuzzer(dogrec_fuzzer dogrec_fuzzer.cc ${CMAKE_CURRENT_SOURCE_DIR}/corpus LIBS dog_core_io)
