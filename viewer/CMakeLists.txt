# The browser replay's viewer (docs/viewer.md): src/ bundled by esbuild (build.mjs) into
# ${PROJECT_BINARY_DIR}/viewer/{viewer.js,index.html}, where mcpc-sim --html finds it. Needs node
# and viewer/node_modules (npm ci from the lockfile; scripts/deps.sh runs it).
find_program(MCPC_NODE node)
set(MCPC_VIEWER_OUT ${PROJECT_BINARY_DIR}/viewer)
if(MCPC_NODE AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/node_modules/esbuild/package.json)
  file(GLOB MCPC_VIEWER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.js)
  add_custom_command(
    OUTPUT ${MCPC_VIEWER_OUT}/viewer.js ${MCPC_VIEWER_OUT}/index.html
    COMMAND ${MCPC_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/build.mjs ${MCPC_VIEWER_OUT}
    DEPENDS ${MCPC_VIEWER_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/index.html
            ${CMAKE_CURRENT_SOURCE_DIR}/build.mjs ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
    COMMENT "viewer: bundling viewer/src with esbuild")
  add_custom_target(mcpc_viewer ALL DEPENDS ${MCPC_VIEWER_OUT}/viewer.js)
  if(TARGET mcpc-sim)
    add_dependencies(mcpc-sim mcpc_viewer)
  endif()
  install(FILES ${MCPC_VIEWER_OUT}/viewer.js ${MCPC_VIEWER_OUT}/index.html
          DESTINATION ${CMAKE_INSTALL_DATADIR}/mcpc/viewer)
  message(STATUS "mcpc: viewer bundled with ${MCPC_NODE}")
else()
  message(STATUS "mcpc: viewer not built (needs node and `npm ci` in viewer/); mcpc-sim --html "
                 "will say so")
endif()

if(MCPC_BUILD_TESTS AND MCPC_NODE)
  # The log parser, the time mapping and the kinematics (no dependency but node).
  add_test(NAME viewer_unit COMMAND ${MCPC_NODE} --test test/unit/
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  # walk_flat and ladder replays in headless chromium: poses against mcpc's kinematics, plots,
  # contacts, screenshots and the frame time of the walk's playback (viewer_report.json).
  if(TARGET mcpc-sim)
    add_test(NAME viewer_browser
             COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:mcpc-sim> -DNODE=${MCPC_NODE}
                     -DVIEWER=${CMAKE_CURRENT_SOURCE_DIR} -DVIEWER_OUT=${MCPC_VIEWER_OUT}
                     -DMOTIONS=${PROJECT_SOURCE_DIR}/examples/motions
                     -DWORK=${CMAKE_CURRENT_BINARY_DIR}/browser_test
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/test/browser/run_browser_test.cmake)
    set_tests_properties(viewer_browser PROPERTIES TIMEOUT 900
                         SKIP_REGULAR_EXPRESSION "mcpc-viewer browser test skipped")
    # scripts/replays.sh over a folder of two motions: walk_flat's first 0.4 s gets its replay
    # folder, the centroidal-only cartwheel is reported without one.
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/node_modules/esbuild/package.json)
      set(MCPC_REPLAY_MOTIONS ${CMAKE_CURRENT_BINARY_DIR}/replay_motions)
      file(MAKE_DIRECTORY ${MCPC_REPLAY_MOTIONS})
      file(COPY ${PROJECT_SOURCE_DIR}/examples/motions/walk_flat.yaml
                ${PROJECT_SOURCE_DIR}/examples/motions/cartwheel.yaml
           DESTINATION ${MCPC_REPLAY_MOTIONS})
      add_test(NAME viewer_replays_script
               COMMAND ${PROJECT_SOURCE_DIR}/scripts/replays.sh
                       ${CMAKE_CURRENT_BINARY_DIR}/replays --motions ${MCPC_REPLAY_MOTIONS}
                       -- --duration 0.4)
      set_tests_properties(viewer_replays_script PROPERTIES
        ENVIRONMENT "MCPC_BUILD_DIR=${PROJECT_BINARY_DIR}"
        PASS_REGULAR_EXPRESSION "cartwheel +no replay \\(exit 2\\): motion 'cartwheel' is centroidal-only.*walk_flat +(performed|not_performed) +[0-9.]+[KM].*replays.sh: 1 replays in")
    endif()
  endif()
endif()
