# RecordParser over arbitrary bytes: must never crash, and must keep its documented invariants.
dog_fuzzer(dogrec_fuzzer dogrec_fuzzer.cc ${CMAKE_CURRENT_SOURCE_DIR}/corpus LIBS dog_core_io)
# The same bytes as a file read the way dogctl reads recordings (FrameSource, ParseFrame) with
# every payload decoded (grid, ground truth, stored result). Shares the seed corpus.
dog_fuzzer(dogrec_frames_fuzzer dogrec_frames_fuzzer.cc ${CMAKE_CURRENT_SOURCE_DIR}/corpus
           LIBS dogctl_tools dogctl_lib dog_wire)
