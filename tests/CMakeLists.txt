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
