# The dashboard's files, embedded (serve/assets.h): regenerated when the list
# or a listed file changes.
set(asset_list ${PROJECT_SOURCE_DIR}/dashboard/assets.txt)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${asset_list})
file(STRINGS ${asset_list} asset_lines REGEX "^/")
set(asset_files)
foreach(line IN LISTS asset_lines)
  if(line MATCHES "^/[^ ]* +([^ ]+)$")
    list(APPEND asset_files ${PROJECT_SOURCE_DIR}/${CMAKE_MATCH_1})
    # uPlot comes from dashboard/node_modules (npm ci, docs/serve.md "Dashboard").
    if(NOT EXISTS ${PROJECT_SOURCE_DIR}/${CMAKE_MATCH_1})
      message(FATAL_ERROR "The dashboard file ${CMAKE_MATCH_1} (dashboard/assets.txt) is missing: "
                          "run scripts/install-deps.sh (it runs `npm ci` in dashboard/ for uPlot), "
                          "then configure again.")
    endif()
  endif()
endforeach()
set(asset_inc ${CMAKE_CURRENT_BINARY_DIR}/generated/serve_assets.inc)
add_custom_command(OUTPUT ${asset_inc}
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -DLIST=${asset_list} -DOUT=${asset_inc}
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_assets.cmake
  DEPENDS ${asset_list} ${asset_files} ${PROJECT_SOURCE_DIR}/cmake/embed_assets.cmake
  COMMENT "Embedding the dashboard's files")

apprentice_add_module(serve
  SOURCES
    protocol.cc
    metrics.cc
    session.cc
    model_files.cc
    predictor.cc
    recognizer.cc
    server.cc
    client.cc
    replay.cc
    assets.cc
    beast.cc
    ${asset_inc}
  DEPENDS apprentice::core apprentice::io apprentice::pbd apprentice::assist
    apprentice::recognition
  PRIVATE_DEPENDS fmt::fmt Threads::Threads)
target_include_directories(apprentice_serve PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
# Beast's headers are seen only in src/serve (the public headers keep them out).
target_compile_definitions(apprentice_serve PRIVATE BOOST_ASIO_SEPARATE_COMPILATION
                                                    BOOST_BEAST_SEPARATE_COMPILATION
                                                    BOOST_ASIO_NO_DEPRECATED)
