dog_test(wire_test SOURCES grid_codec_test.cc response_codec_test.cc
         LIBS dog_wire dog_test_util)
