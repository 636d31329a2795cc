# Debian packages (CPack DEB): `cmake --build --preset <preset> --target package` makes
# build/<preset>/kestrel_<version>_<arch>.deb with
#   /usr/bin/kestrel, kestrel-replay, kestrel-eval
#   /etc/kestrel/kestrel.yaml          (conffile: the example configuration)
#   /lib/systemd/system/kestrel.service
#   /var/lib/kestrel/                  (the service's working directory: flight logs, tlogs)
# and maintainer scripts (packaging/debian) that create the kestrel system user (dialout, video).
# Depends: the C/C++ runtime, and the Debian packages that own the OpenCV libraries this build
# links (asked from dpkg for the target architecture, so that a cross build names arm64/armhf's
# packages too); tests/package checks it against the binaries' DT_NEEDED entries.

install(TARGETS kestrel-replay kestrel-eval RUNTIME DESTINATION bin)
install(FILES ${PROJECT_SOURCE_DIR}/app/kestrel/kestrel.example.yaml DESTINATION /etc/kestrel RENAME kestrel.yaml)
install(FILES ${CMAKE_CURRENT_LIST_DIR}/kestrel.service DESTINATION /lib/systemd/system)
install(DIRECTORY DESTINATION /var/lib/kestrel)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION share/doc/kestrel)

if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64)$")
  set(KESTREL_DEB_ARCH arm64)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^arm")
  set(KESTREL_DEB_ARCH armhf)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(KESTREL_DEB_ARCH amd64)
else()
  set(KESTREL_DEB_ARCH ${CMAKE_SYSTEM_PROCESSOR})
endif()

# The package owning a linked shared library, "name (>= upstream version)"; the Debian 12 name
# when dpkg cannot tell (e.g. a library outside dpkg's database).
function(_kestrel_deb_owner lib fallback out)
  get_filename_component(real "${lib}" REALPATH)
  set(dep "${fallback}")
  find_program(_kestrel_dpkg_query dpkg-query)
  if(_kestrel_dpkg_query)
    execute_process(COMMAND ${_kestrel_dpkg_query} -S "${real}" OUTPUT_VARIABLE owner RESULT_VARIABLE rc
                    ERROR_QUIET OUTPUT_STRIP_TRAILING_WHITESPACE)
    if(rc EQUAL 0 AND owner MATCHES "^([^:, ]+)(:[a-z0-9]+)?: ")
      set(pkg "${CMAKE_MATCH_1}")
      set(qual "${pkg}${CMAKE_MATCH_2}")
      execute_process(COMMAND ${_kestrel_dpkg_query} -W -f=\${Version} "${qual}" OUTPUT_VARIABLE ver
                      RESULT_VARIABLE rc2 ERROR_QUIET OUTPUT_STRIP_TRAILING_WHITESPACE)
      # Upstream part of the version (drop the epoch and the Debian revision).
      string(REGEX REPLACE "^[0-9]+:" "" ver "${ver}")
      string(REGEX REPLACE "-[^-]*$" "" ver "${ver}")
      if(rc2 EQUAL 0 AND ver)
        set(dep "${pkg} (>= ${ver})")
      else()
        set(dep "${pkg}")
      endif()
    endif()
  endif()
  set(${out} "${dep}" PARENT_SCOPE)
endfunction()

set(_kestrel_depends "libc6 (>= 2.34)" "libgcc-s1 (>= 3.0)" "libstdc++6 (>= 12)")
foreach(m core imgproc video)
  _kestrel_deb_owner("${KESTREL_OPENCV_${m}_LIB}" "libopencv-${m}406" _d)
  list(APPEND _kestrel_depends "${_d}")
endforeach()
list(JOIN _kestrel_depends ", " KESTREL_DEB_DEPENDS)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME kestrel)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_VENDOR "Kestrel")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "onboard target tracking and following for multirotor companion computers")
set(CPACK_PACKAGE_DESCRIPTION "Kestrel tracks moving ground targets in a downward camera's video and flies a\n"
    "multirotor after the selected one through MAVLink 2 (PX4, ArduPilot). Runs as the\n"
    "systemd service kestrel.service with a watchdog; configuration in /etc/kestrel.")
string(JOIN "" CPACK_PACKAGE_DESCRIPTION ${CPACK_PACKAGE_DESCRIPTION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_PACKAGE_CONTACT "Kestrel maintainers <kestrel@localhost>")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE ${KESTREL_DEB_ARCH})
set(CPACK_DEBIAN_PACKAGE_DEPENDS "${KESTREL_DEB_DEPENDS}")
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${CMAKE_CURRENT_LIST_DIR}/debian/conffiles ${CMAKE_CURRENT_LIST_DIR}/debian/postinst
    ${CMAKE_CURRENT_LIST_DIR}/debian/prerm ${CMAKE_CURRENT_LIST_DIR}/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)
# Absolute destinations (/etc, /lib/systemd, /var/lib) are what a Debian package holds.
set(CPACK_WARN_ON_ABSOLUTE_INSTALL_DESTINATION OFF)
include(CPack)
