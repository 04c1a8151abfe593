# bytes -> dogctl label import's annotation parsers (COCO instances JSON, CVAT for images 1.1 XML,
# Label Studio JSON export). Must never crash; malformed input is an INVALID_ARGUMENT that names
# the field. One target per format, each with its own committed seed corpus (corpus/<format>/).
foreach(format coco cvat labelstudio)
  dog_fuzzer(label_import_${format}_fuzzer label_import_${format}_fuzzer.cc
             ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${format}
             LIBS dogctl_tools absl::status absl::statusor)
endforeach()
