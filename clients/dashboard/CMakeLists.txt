# coevo dashboard (docs/VIEWING.md): a web server over the service's gRPC API and over run
# directories. Its pages' scripts (clients/viz/dashboard.js), uPlot for the charts and marked for
# the studies' Markdown (both installed in clients/viz by `npm ci`) are inlined into the binary.
set(_gen ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${_gen})
add_custom_command(
  OUTPUT ${_gen}/dashboard/dashboard.pb.cc ${_gen}/dashboard/dashboard.pb.h
  COMMAND protobuf::protoc --cpp_out=${_gen} -I ${PROJECT_SOURCE_DIR}/clients -I ${PROJECT_SOURCE_DIR}/proto
          ${CMAKE_CURRENT_SOURCE_DIR}/dashboard.proto
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/dashboard.proto ${COEVO_SERVICE_PROTO} protobuf::protoc
  COMMENT "Generating C++ from the dashboard's API messages"
  VERBATIM)

include(CoevoEmbed)
set(_viz ${PROJECT_SOURCE_DIR}/clients/viz)
set(COEVO_UPLOT_DIR ${_viz}/node_modules/uplot/dist CACHE PATH "uPlot's dist folder (clients/viz: npm ci)")
set(COEVO_MARKED_JS ${_viz}/node_modules/marked/lib/marked.umd.js CACHE FILEPATH "marked's UMD build (clients/viz: npm ci)")
foreach(_f ${COEVO_UPLOT_DIR}/uPlot.iife.min.js ${COEVO_MARKED_JS})
  if(NOT EXISTS ${_f})
    message(WARNING "${_f} is missing (run `npm ci` in clients/viz): coevo dashboard will refuse to start")
  endif()
endforeach()
coevo_embed_text(${_gen}/dashboard/dashboard_assets.h coevo::dashboard::assets
                 UPlotJs ${COEVO_UPLOT_DIR}/uPlot.iife.min.js
                 UPlotCss ${COEVO_UPLOT_DIR}/uPlot.min.css
                 MarkedJs ${COEVO_MARKED_JS}
                 DashboardJs ${_viz}/dashboard.js
                 DashboardCss ${_viz}/dashboard.css)

find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)

add_library(coevo_dashboard ${_gen}/dashboard/dashboard.pb.cc rows.cc runs_source.cc service_source.cc server.cc)
target_include_directories(coevo_dashboard PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/clients> $<BUILD_INTERFACE:${_gen}>)
target_link_libraries(coevo_dashboard PUBLIC coevo_client coevo_service_proto absl::status absl::statusor
                                             absl::synchronization absl::time
                                      PRIVATE coevo_optimizers coevo_io PkgConfig::HTTPLIB absl::strings Threads::Threads)
