# Unit tests of core/grid, one executable per source file.
dog_test(core_grid_grid_test SOURCES grid_test.cc LIBS dog_core_grid LABELS unit)
dog_test(core_grid_plane_codec_test SOURCES plane_codec_test.cc LIBS dog_core_grid LABELS unit)
dog_test(core_grid_validate_test SOURCES validate_test.cc LIBS dog_core_grid LABELS unit)
dog_test(core_grid_derived_test SOURCES derived_test.cc LIBS dog_core_grid dog_test_util
         LABELS unit)
dog_test(core_grid_encoding_test SOURCES encoding_test.cc LIBS dog_core_grid dog_test_util
         LABELS unit)
