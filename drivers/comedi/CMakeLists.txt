# The rig's backends: NI PCI-6025E through comedilib, JR3 through jr3_pci or /dev/jr3.
#
# armd_comedi       the backend code; compiled against comedilib.h but NOT linked to
#                   libcomedi, so the tests can link their comedilib double instead.
# armd_comedi_real  armd_comedi + the real libcomedi (what the armd program links).

find_path(COMEDI_INCLUDE_DIR comedilib.h)
if(NOT COMEDI_INCLUDE_DIR)
  message(FATAL_ERROR "comedilib.h not found: install libcomedi-dev (bash tools/setup.sh), or configure with -DARMD_WITH_COMEDI=OFF")
endif()

add_library(armd_comedi STATIC
  comedi_settings.cpp
  daq_layout.cpp
  jr3.cpp
  comedi_backend.cpp
  comedi_describe.cpp
  system_calls.cpp
  rig_tools.cpp
)
target_include_directories(armd_comedi PUBLIC ${PROJECT_SOURCE_DIR}/drivers ${COMEDI_INCLUDE_DIR})
target_link_libraries(armd_comedi PUBLIC armd_runtime)

# The real library: pkg-config's comedilib.pc when there is one, else find_library.
find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND)
  pkg_check_modules(COMEDILIB QUIET IMPORTED_TARGET comedilib>=0.10)
endif()
add_library(armd_comedi_real INTERFACE)
if(COMEDILIB_FOUND)
  target_link_libraries(armd_comedi_real INTERFACE armd_comedi PkgConfig::COMEDILIB)
else()
  find_library(COMEDI_LIB comedi)
  if(NOT COMEDI_LIB)
    message(FATAL_ERROR "libcomedi not found: install libcomedi-dev (bash tools/setup.sh), or configure with -DARMD_WITH_COMEDI=OFF")
  endif()
  target_link_libraries(armd_comedi_real INTERFACE armd_comedi ${COMEDI_LIB} m)
endif()
