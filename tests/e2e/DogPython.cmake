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
