# Simulator test suites (the strain and reconstruction suites live in their folders).
strabo_add_test(NAME test_core SOURCES test_rotation.cpp LIBS strabo_core)
strabo_add_test(NAME test_model SOURCES test_model_files.cpp LIBS strabo_model strabo_plant)
strabo_add_test(NAME test_geometry SOURCES test_wrapping.cpp LIBS strabo_plant)
strabo_add_test(NAME test_mechanics SOURCES test_mechanics.cpp LIBS strabo_control)
strabo_add_test(NAME test_physiology SOURCES test_physiology.cpp LIBS strabo_control)
strabo_add_test(NAME test_cli SOURCES test_cli.cpp LIBS strabo_core)
add_dependencies(test_cli strabo)
strabo_add_test(NAME test_control SOURCES test_control.cpp LIBS strabo_control)
strabo_add_test(NAME test_clinic SOURCES test_clinic.cpp LIBS strabo_clinic)
# Cross-check of the closed-form wrap against Simbody's CablePath (the one test that uses it).
strabo_add_test(NAME test_cablepath SOURCES test_cablepath.cpp LIBS strabo_plant)
target_link_libraries(test_cablepath PRIVATE ${Simbody_LIBRARIES})
target_include_directories(test_cablepath SYSTEM PRIVATE ${Simbody_INCLUDE_DIR})
strabo_add_test(NAME test_pulleys SOURCES test_pulleys.cpp LIBS strabo_control strabo_clinic)
strabo_add_test(NAME test_segments SOURCES test_segments.cpp LIBS strabo_control strabo_results)
# Input reliability (truncated images, ambiguous CSV, the CLI's reproducers); GDCM to damage
# test DICOM slices.
if(TARGET strabo_volume)
  strabo_add_test(NAME test_inputs SOURCES test_inputs.cpp LIBS strabo_volume strabo_core TIMEOUT 120)
  target_include_directories(test_inputs PRIVATE ${GDCM_INCLUDE_DIR})
  target_link_libraries(test_inputs PRIVATE ${GDCM_gdcmMSFF_LIBRARY} ${GDCM_gdcmDSED_LIBRARY} ${GDCM_gdcmCommon_LIBRARY})
  add_dependencies(test_inputs strabo)
endif()
# Crashing inputs the fuzzers found (tests/data/fuzz/), replayed.
strabo_add_test(NAME test_fuzz_regressions SOURCES test_fuzz_regressions.cpp LIBS strabo_core)
