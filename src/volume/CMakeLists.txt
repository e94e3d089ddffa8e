# volume: NIfTI / DICOM image volumes in world (RAS) millimetres (nifticlib, GDCM; no OpenCV),
# used by reconstruction/ (MRI in) and strain/ (NIfTI masks). Built only with
# STRABO_WITH_RECONSTRUCTION (its libraries are the reconstruction's dependencies); strain/
# links it through generator expressions and reports a clear error on mask input without it.
find_path(NIFTI_INCLUDE_DIR nifti1_io.h PATH_SUFFIXES nifti)
find_library(NIFTI_NIFTIIO_LIBRARY niftiio)  # NOT nifti2: same symbols, other struct layout
find_library(NIFTI_ZNZ_LIBRARY znz)
find_package(ZLIB REQUIRED)
if(NOT NIFTI_INCLUDE_DIR OR NOT NIFTI_NIFTIIO_LIBRARY OR NOT NIFTI_ZNZ_LIBRARY)
  message(FATAL_ERROR "nifticlib not found (Debian: libnifti2-dev): need nifti1_io.h, libniftiio, libznz")
endif()
# GDCM's CMake config on Debian 12 works but warns about ~30 missing executables on every
# configure; find the libraries directly (their .so files carry their own dependencies).
find_path(GDCM_INCLUDE_DIR gdcmImageReader.h PATH_SUFFIXES gdcm-3.0)
foreach(_lib gdcmMSFF gdcmIOD gdcmDSED gdcmDICT gdcmCommon)
  find_library(GDCM_${_lib}_LIBRARY ${_lib})
  if(NOT GDCM_${_lib}_LIBRARY)
    message(FATAL_ERROR "GDCM library ${_lib} not found (Debian: libgdcm-dev)")
  endif()
  list(APPEND GDCM_LIBS ${GDCM_${_lib}_LIBRARY})
endforeach()
if(NOT GDCM_INCLUDE_DIR)
  message(FATAL_ERROR "GDCM headers not found (Debian: libgdcm-dev)")
endif()

file(GLOB STRABO_VOLUME_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
add_library(strabo_volume STATIC ${STRABO_VOLUME_SOURCES})
add_library(strabo::volume ALIAS strabo_volume)
strabo_layer(strabo_volume volume)
target_include_directories(strabo_volume PRIVATE ${NIFTI_INCLUDE_DIR} ${GDCM_INCLUDE_DIR})
target_link_libraries(strabo_volume PUBLIC strabo_core
                      PRIVATE ${NIFTI_NIFTIIO_LIBRARY} ${NIFTI_ZNZ_LIBRARY} ZLIB::ZLIB ${GDCM_LIBS})
