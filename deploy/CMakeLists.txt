# Installation and packaging: `cmake --install BUILD` (binaries, configuration, models folder,
# systemd unit, operations docs) and `cpack -G DEB` in the build folder (a .deb of the same tree).
# Paths follow GNUInstallDirs under CMAKE_INSTALL_PREFIX (default /usr/local; configure with
# -DCMAKE_INSTALL_PREFIX=/usr for a distribution-style package):
#   PREFIX/bin/{dogserve,dogctl,dogsim}
#   SYSCONFDIR/dogserve/dogserve.yaml       (/etc/dogserve for prefix /usr; a dpkg conffile)
#   PREFIX/share/dogserve/models/           (shipped models; read-only for the service)
#   PREFIX/lib/systemd/system/dogserve.service
#   PREFIX/share/doc/dogserve/
include(GNUInstallDirs)

foreach(_dog_bin dogserve dogctl dogsim)
  if(TARGET ${_dog_bin})
    install(TARGETS ${_dog_bin} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
  endif()
endforeach()

set(DOG_INSTALL_CONFIG_DIR ${CMAKE_INSTALL_FULL_SYSCONFDIR}/dogserve)
set(DOG_INSTALL_MODEL_DIR ${CMAKE_INSTALL_DATADIR}/dogserve/models)
install(FILES ${CMAKE_SOURCE_DIR}/configs/dogserve.yaml
        DESTINATION ${DOG_INSTALL_CONFIG_DIR} COMPONENT runtime)
# The models folder always exists (the unit names it read-only); shipped models, once the
# repository has models/, are installed into it.
install(DIRECTORY DESTINATION ${DOG_INSTALL_MODEL_DIR} COMPONENT runtime)
if(EXISTS ${CMAKE_SOURCE_DIR}/models)
  install(DIRECTORY ${CMAKE_SOURCE_DIR}/models/ DESTINATION ${DOG_INSTALL_MODEL_DIR}
          COMPONENT runtime)
endif()
install(FILES ${CMAKE_SOURCE_DIR}/README.md ${CMAKE_SOURCE_DIR}/docs/metrics.md
              ${CMAKE_SOURCE_DIR}/docs/operations.md
        DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT runtime OPTIONAL)
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/systemd/dogserve-gpu.conf
              ${CMAKE_CURRENT_SOURCE_DIR}/systemd/dogserve-security.conf
        DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples COMPONENT runtime)

# deploy/systemd/dogserve.service is written for prefix /usr; the installed copy names the paths
# of this prefix.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/systemd/dogserve.service _dog_unit)
string(REPLACE "/usr/bin/dogserve" "${CMAKE_INSTALL_FULL_BINDIR}/dogserve" _dog_unit "${_dog_unit}")
string(REPLACE "/etc/dogserve" "${DOG_INSTALL_CONFIG_DIR}" _dog_unit "${_dog_unit}")
string(REPLACE "/usr/share/doc/dogserve" "${CMAKE_INSTALL_FULL_DOCDIR}" _dog_unit "${_dog_unit}")
string(REPLACE "/usr/share/dogserve" "${CMAKE_INSTALL_FULL_DATADIR}/dogserve" _dog_unit
               "${_dog_unit}")
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/dogserve.service CONTENT "${_dog_unit}"
     @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${CMAKE_CURRENT_SOURCE_DIR}/systemd/dogserve.service)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/dogserve.service
        DESTINATION lib/systemd/system COMPONENT runtime)

# --- CPack: one .deb with everything above ---
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/debian/conffiles
     CONTENT "${DOG_INSTALL_CONFIG_DIR}/dogserve.yaml\n")
set(CPACK_PACKAGE_NAME dogserve)
set(CPACK_PACKAGE_VENDOR "dogserve")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "Inference server for dynamic occupancy grid maps (gRPC, Prometheus metrics)")
set(CPACK_PACKAGE_DESCRIPTION
    "dogserve answers, per dynamic occupancy grid frame, which cells are dynamic, the moving objects in them and the classical Nuss et al. decision, over gRPC. Includes dogctl and dogsim.")
set(CPACK_PACKAGING_INSTALL_PREFIX ${CMAKE_INSTALL_PREFIX})
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "dogserve developers <dogserve@example.invalid>")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${CMAKE_CURRENT_BINARY_DIR}/debian/conffiles)
set(CPACK_GENERATOR DEB)
set(CPACK_SOURCE_GENERATOR TGZ)
set(CPACK_SOURCE_IGNORE_FILES "/\\\\.git/" "/build[^/]*/")
include(CPack)
