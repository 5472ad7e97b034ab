# How hard each kind of code is optimized. The product (the engine, the optimizers, api/, the
# dashboard, what embedders link) compiles at the build type's level (Release: -O3; a sanitizer
# build: -O1, cmake/CoevoSanitize.cmake). Code whose speed no figure depends on, the test
# binaries' own sources and the CLI's flag parsing over the libraries, compiles lower: it spends
# most of its compile time in optimizing GoogleTest's and CLI11's inline code. In the main build
# -O1 builds it about 30% faster (robot_test.cc 11.4 s -> 8.3 s, plot_command.cc 7.9 s -> 5.6 s on
# this 2-core machine); under ASan and UBSan, -O0 (robot_test.cc 12.2 s -> 8.7 s), the libraries
# it tests staying at -O1 (docs/TESTING.md "Build time"). What it computes is the same at any
# level: no -ffast-math, -ffp-contract=off (CMakeLists.txt).
#
# coevo_optimize_for_compile_time(TARGET): TARGET's own sources at that level (after the build
# type's flags, so it wins); the libraries it links keep theirs.
function(coevo_optimize_for_compile_time target)
  if(COEVO_SANITIZE)
    target_compile_options(${target} PRIVATE -O0)
  else()
    target_compile_options(${target} PRIVATE $<$<CONFIG:Release,RelWithDebInfo>:-O1>)
  endif()
endfunction()
