# Deployment and operations (deploy/, docker/, the install rules): Python scripts (python3-yaml,
# python3-grpcio) that pick free loopback ports, bound every wait and stop what they start.
# Label: deploy. Static checks run without a build; the others use the built binaries and the
# build folder (cmake --install, cpack).
include(${CMAKE_SOURCE_DIR}/tests/e2e/DogPython.cmake)
include(GNUInstallDirs)
set(_d ${CMAKE_CURRENT_SOURCE_DIR})

find_program(DOG_PROMTOOL promtool)
find_program(DOG_KUBECTL kubectl)
find_program(DOG_SYSTEMD_ANALYZE systemd-analyze)
foreach(_tool PROMTOOL KUBECTL)
  if(NOT DOG_${_tool})
    message(WARNING "tests/deploy: ${_tool} not found; its deploy test will fail")
    set(DOG_${_tool} ${_tool}-not-found)
  endif()
endforeach()

add_test(NAME deploy.prometheus_grafana
         COMMAND ${DOG_PYTHON3} ${_d}/prometheus_grafana.py --promtool ${DOG_PROMTOOL})
add_test(NAME deploy.k8s COMMAND ${DOG_PYTHON3} ${_d}/k8s_manifests.py --kubectl ${DOG_KUBECTL})
set_tests_properties(deploy.prometheus_grafana deploy.k8s PROPERTIES LABELS deploy TIMEOUT 60)

if(NOT TARGET dogserve OR NOT TARGET dogctl)
  add_test(NAME deploy.docker COMMAND ${DOG_PYTHON3} ${_d}/docker_files.py)
  set_tests_properties(deploy.docker PROPERTIES LABELS deploy TIMEOUT 60)
  message(WARNING "tests/deploy: no dogserve/dogctl target; server deploy tests not registered")
  return()
endif()

add_test(NAME deploy.docker
         COMMAND ${DOG_PYTHON3} ${_d}/docker_files.py --dogserve $<TARGET_FILE:dogserve>)
set(_bins --dogserve $<TARGET_FILE:dogserve> --dogctl $<TARGET_FILE:dogctl>
          --make-recording $<TARGET_FILE:dog_make_recording>)
add_test(NAME deploy.metrics_coverage COMMAND ${DOG_PYTHON3} ${_d}/metrics_coverage.py ${_bins})
add_test(NAME deploy.scale_out COMMAND ${DOG_PYTHON3} ${_d}/scale_out.py ${_bins})
add_test(NAME deploy.install
         COMMAND ${DOG_PYTHON3} ${_d}/install_tree.py --build-dir ${CMAKE_BINARY_DIR}
                 --prefix ${CMAKE_INSTALL_PREFIX} --bindir ${CMAKE_INSTALL_FULL_BINDIR}
                 --sysconfdir ${CMAKE_INSTALL_FULL_SYSCONFDIR}
                 --datadir ${CMAKE_INSTALL_FULL_DATADIR} --docdir ${CMAKE_INSTALL_FULL_DOCDIR}
                 --systemd-analyze "${DOG_SYSTEMD_ANALYZE}")
add_test(NAME deploy.deb
         COMMAND ${DOG_PYTHON3} ${_d}/deb_package.py --build-dir ${CMAKE_BINARY_DIR}
                 --prefix ${CMAKE_INSTALL_PREFIX} --sysconfdir ${CMAKE_INSTALL_FULL_SYSCONFDIR}
                 --version ${PROJECT_VERSION})
set_tests_properties(deploy.docker deploy.metrics_coverage deploy.scale_out deploy.install
                     deploy.deb PROPERTIES LABELS deploy TIMEOUT 90)
# Both run the install of the whole build folder; dogsim must exist for it.
set_tests_properties(deploy.install deploy.deb PROPERTIES RESOURCE_LOCK dog_install)
