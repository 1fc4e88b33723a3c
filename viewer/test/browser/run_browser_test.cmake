# ctest driver of the browser test (viewer/CMakeLists.txt): writes the walk_flat and ladder
# replays with mcpc-sim --html into WORK, then runs replay.test.mjs on them in headless chromium.
# Skipped (ctest SKIP_REGULAR_EXPRESSION) with the reason when the viewer could not be built
# (no node_modules) or chromium / puppeteer-core cannot be had; any other failure fails.
if(NOT EXISTS ${VIEWER_OUT}/viewer.js)
  message("mcpc-viewer browser test skipped: the viewer is not built (no viewer/node_modules: "
          "run npm ci in viewer/, scripts/deps.sh does)")
  return()
endif()
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
set(replay_args)
foreach(motion walk_flat ladder)
  execute_process(COMMAND ${EXE} ${MOTIONS}/${motion}.yaml --out ${WORK} --no-plots
                          --html ${WORK}/${motion}
                  RESULT_VARIABLE rc OUTPUT_FILE ${WORK}/${motion}.json ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "mcpc-sim ${motion} --html: exit ${rc}: ${err}")
  endif()
  file(GLOB files ${WORK}/${motion}/*)
  set(bytes 0)
  foreach(f ${files})
    file(SIZE ${f} s)
    math(EXPR bytes "${bytes} + ${s}")
  endforeach()
  message("replay ${motion}: ${bytes} bytes in ${WORK}/${motion}")
  list(APPEND replay_args --replay ${motion}=${WORK}/${motion})
endforeach()
execute_process(COMMAND ${NODE} ${VIEWER}/test/browser/replay.test.mjs ${replay_args}
                        --playback walk_flat --screenshots ${WORK}/screenshots
                        --report ${WORK}/viewer_report.json
                WORKING_DIRECTORY ${VIEWER} RESULT_VARIABLE rc)
if(rc EQUAL 77)
  message("mcpc-viewer browser test skipped (the reason is above)")
elseif(NOT rc EQUAL 0)
  message(FATAL_ERROR "browser test failed: exit ${rc}")
endif()
