# The Debian package (packaging/): built with cpack from this build tree, its contents, control
# fields, Depends against the binaries' shared libraries, the unit file (systemd-analyze verify),
# the maintainer scripts (against command stubs), and the installed kestrel --check-config on the
# installed configuration in a scratch root.
# A sanitizer build is not a package anyone installs (its binaries need libasan).
if(KESTREL_SANITIZE)
  return()
endif()
string(JOIN " " _kestrel_pkg_emu ${CMAKE_CROSSCOMPILING_EMULATOR})
add_test(NAME package_deb
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_package.sh ${PROJECT_BINARY_DIR} ${PROJECT_VERSION}
                 ${KESTREL_DEB_ARCH} "${CMAKE_LIBRARY_ARCHITECTURE}")
set_tests_properties(package_deb PROPERTIES LABELS package TIMEOUT 300
                     ENVIRONMENT "KESTREL_EMULATOR=${_kestrel_pkg_emu}")
