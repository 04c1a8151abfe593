# DOG_PYTHON3: the Python interpreter for the e2e and Python tests. Debian's python3 comes first,
# since python3-grpcio and python3-protobuf are installed for it (other interpreters on PATH,
# such as virtual environments, usually lack them).
if(NOT DOG_PYTHON3)
  find_program(DOG_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
  if(NOT DOG_PYTHON3)
    find_program(DOG_PYTHON3 NAMES python3 REQUIRED)
  endif()
  set(DOG_PYTHON3 ${DOG_PYTHON3} CACHE FILEPATH "Python 3 for the e2e and Python tests" FORCE)
endif()

# Where target dog_python_stubs (tests/python) generates the dog.v1 and grpc.health.v1 modules.
# Tests that import them require the CTest fixture `dog_python_stubs`, which builds that target
# first (so the stubs exist also when only some targets were built).
set(DOG_PY_GEN ${CMAKE_BINARY_DIR}/tests/python/gen)
