# Per-layer include trees. A layer's headers are reachable as "<layer>/x.hpp" only from the
# targets that link that layer's library (directly, or through a layer above it), so an
# #include of a layer above -- a back-edge in src/'s layering (docs/architecture.md) -- fails to
# compile instead of waiting for review. Each tree is a build directory holding one symbolic
# link, <layer> -> src/<layer>; the library exports it as its include directory.
#
#   strabo_layer(<target> <layer> [PRIVATE])   PUBLIC unless PRIVATE (executables, modules)
function(strabo_layer target layer)
  set(scope PUBLIC)
  if(ARGC GREATER 2)
    set(scope ${ARGV2})
  endif()
  set(tree "${PROJECT_BINARY_DIR}/layers/${layer}")
  if(NOT EXISTS "${tree}/${layer}")
    file(MAKE_DIRECTORY "${tree}")
    file(CREATE_LINK "${PROJECT_SOURCE_DIR}/src/${layer}" "${tree}/${layer}" SYMBOLIC)
  endif()
  target_include_directories(${target} ${scope} "${tree}")
endfunction()
