# core: conventions, units, I/O, geometry (Eigen only; no Simbody, no OpenCV).
file(GLOB STRABO_CORE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp")
add_library(strabo_core STATIC ${STRABO_CORE_SOURCES})
add_library(strabo::core ALIAS strabo_core)
target_include_directories(strabo_core PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(strabo_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)

# The CLI: sources here plus those strain/ and reconstruction/ add with target_sources.
add_executable(strabo cli/main.cpp cli/common.cpp)
target_sources(strabo PRIVATE cli/model_args.cpp cli/motion_plot.cpp)
set_target_properties(strabo PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}")
target_link_libraries(strabo PRIVATE strabo_core CLI11::CLI11)

# model: the orbit as plain data; URDF façade (urdfdom + TinyXML for the extension).
add_library(strabo_model STATIC model/model.cpp model/urdf.cpp)
add_library(strabo::model ALIAS strabo_model)
target_link_libraries(strabo_model PUBLIC strabo_core PRIVATE urdfdom::urdfdom_model PkgConfig::TINYXML)

# plant: mechanics kernel (Eigen) + the Simbody system (Simbody stays in plant.cpp).
add_library(strabo_plant STATIC plant/muscle_law.cpp plant/sphere_wrap.cpp plant/mechanics.cpp
  plant/equilibrium.cpp plant/plant.cpp)
add_library(strabo::plant ALIAS strabo_plant)
target_link_libraries(strabo_plant PUBLIC strabo_model PRIVATE ${Simbody_LIBRARIES})
target_include_directories(strabo_plant SYSTEM PRIVATE ${Simbody_INCLUDE_DIR})

# control: inverse problems (Ipopt).
add_library(strabo_control STATIC control/qp.cpp control/fixation.cpp control/trajectory.cpp
  control/dynamic.cpp control/saccade.cpp control/physiological.cpp)
add_library(strabo::control ALIAS strabo_control)
target_link_libraries(strabo_control PUBLIC strabo_plant PRIVATE PkgConfig::IPOPT)

# clinic: pathologies and surgeries (Model -> Model), binocular alignment and Hess charts.
add_library(strabo_clinic STATIC clinic/clinic.cpp)
add_library(strabo::clinic ALIAS strabo_clinic)
target_link_libraries(strabo_clinic PUBLIC strabo_control)

# results: one writer per result block (JSON/CSV field names and units live here).
add_library(strabo_results STATIC results/results.cpp)
target_link_libraries(strabo_results PUBLIC strabo_plant)

# volume: NIfTI / DICOM volumes (nifticlib, GDCM), for reconstruction/ and strain/.
if(STRABO_WITH_RECONSTRUCTION)
  add_subdirectory(volume)
endif()

# plot: PNG/SVG line and contour plots (PLplot cairo); only plot.cpp sees PLplot.
add_library(strabo_plot STATIC plot/plot.cpp)
target_link_libraries(strabo_plot PUBLIC strabo_core PRIVATE PkgConfig::PLPLOT)

file(GLOB STRABO_CLI_COMMANDS CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/cli/cmd_*.cpp")
target_sources(strabo PRIVATE ${STRABO_CLI_COMMANDS})
target_link_libraries(strabo PRIVATE strabo_control strabo_clinic strabo_results strabo_plot)
