dog_test(record_log_test SOURCES record_log_test.cc LIBS dog_core_io ZLIB::ZLIB LABELS unit)
# Own executable: it replaces the global operator new to observe allocation sizes.
dog_test(record_log_alloc_test SOURCES record_log_alloc_test.cc LIBS dog_core_io dog_test_largest_allocation
  LABELS unit)
dog_test(atomic_file_test SOURCES atomic_file_test.cc LIBS dog_core_io dog_test_largest_allocation
  LABELS unit)
dog_test(npy_writer_test SOURCES npy_writer_test.cc LIBS dog_core_io dog_test_largest_allocation
  LABELS unit)
# OpenCV's decoder (libpng) reads the PNGs back: an independent implementation.
dog_test(png_writer_test SOURCES png_writer_test.cc LIBS dog_core_io ZLIB::ZLIB opencv_core
  opencv_imgcodecs LABELS unit)
dog_test(shared_memory_test SOURCES shared_memory_test.cc LIBS dog_core_io LABELS unit)
