# mcpc-sim with hostile motion names and file names: no command runs, nothing is written outside
# --out, the output files are named after the motion file, and an unwritable --out fails before
# the run (exit 2). Run as: cmake -DEXE=... -DMOTION=walk_flat.yaml -DWORK=dir -P this-file.
cmake_minimum_required(VERSION 3.16)
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}/in")
file(READ "${MOTION}" original)

# Each case: a motion `name:` and a motion file name. The names try a shell injection through
# the plot command (quotes, $(), backticks, ';'), paths out of --out ('../', '/'), a hidden file
# and control characters. CMake lists split at ';', so the names spell it <SEMI>.
set(sentinel "${WORK}/INJECTED")
set(names
    "q'<SEMI> touch INJECTED<SEMI> echo '"
    "$(touch ${sentinel})"
    "`touch ${sentinel}`"
    "../../escaped"
    "/tmp/absolute_escape"
    "a/b/c"
    ".hidden"
    "tab\there")
set(files
    "plain.yaml"
    "x'$(touch INJECTED)'.yaml"
    "..yaml"
    "--out.yaml"
    "with space.yaml"
    "q'<SEMI>touch INJECTED<SEMI>'.yaml"
    "noext"
    ".dotfirst.yaml")
list(LENGTH names n)
math(EXPR last "${n} - 1")
foreach(i RANGE ${last})
  list(GET names ${i} name)
  list(GET files ${i} fname)
  string(REPLACE "<SEMI>" ";" name "${name}")
  string(REPLACE "<SEMI>" ";" fname "${fname}")
  string(REPLACE "\t" "\\t" yaml_name "${name}")
  string(REPLACE "\"" "\\\"" yaml_name "${yaml_name}")
  string(REGEX MATCH "\nname: [^\n]*\n" name_line "${original}")
  string(REPLACE "${name_line}" "\nname: \"${yaml_name}\"\n" text "${original}")
  set(case_dir "${WORK}/case${i}")
  file(MAKE_DIRECTORY "${case_dir}/in" "${case_dir}/cwd")
  file(WRITE "${case_dir}/in/${fname}" "${text}")
  execute_process(COMMAND ${EXE} "${case_dir}/in/${fname}" --out "${case_dir}/out" --duration 0.2
                  WORKING_DIRECTORY "${case_dir}/cwd"
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  set(what "case ${i} (name '${name}', file '${fname}')")
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what}: exit ${rc}\n${out}${err}")
  endif()
  if(EXISTS "${sentinel}" OR EXISTS "${case_dir}/cwd/INJECTED" OR EXISTS "${case_dir}/in/INJECTED")
    message(FATAL_ERROR "${what}: a command ran")
  endif()
  # Nothing written beside the case's three folders, in the working folder or beside the motion
  # file; inside --out, plain file names only. (GLOB lists split names at ';': compare joined.)
  file(GLOB top LIST_DIRECTORIES true RELATIVE "${case_dir}" "${case_dir}/*" "${case_dir}/.*")
  file(GLOB cwd_files LIST_DIRECTORIES true "${case_dir}/cwd/*" "${case_dir}/cwd/.*")
  file(GLOB in_files LIST_DIRECTORIES true RELATIVE "${case_dir}" "${case_dir}/in/*"
       "${case_dir}/in/.*")
  if(NOT top STREQUAL "cwd;in;out" OR cwd_files OR NOT in_files STREQUAL "in/${fname}")
    message(FATAL_ERROR "${what}: wrote outside --out: [${top}] [${cwd_files}] [${in_files}]")
  endif()
  file(GLOB_RECURSE written LIST_DIRECTORIES true RELATIVE "${case_dir}/out" "${case_dir}/out/*"
       "${case_dir}/out/.*")
  foreach(f ${written})
    if(NOT f MATCHES "^[A-Za-z0-9_-][A-Za-z0-9_.-]*$")
      message(FATAL_ERROR "${what}: wrote 'out/${f}'")
    endif()
  endforeach()
  string(REGEX REPLACE "\\.[^.]*$" "" stem "${fname}")
  if(stem STREQUAL "")
    set(stem "${fname}")
  endif()
  string(REGEX REPLACE "[^A-Za-z0-9_.-]" "_" stem "${stem}")
  string(REGEX REPLACE "^\\." "_" stem "${stem}")
  if(NOT EXISTS "${case_dir}/out/${stem}.csv")
    message(FATAL_ERROR "${what}: no out/${stem}.csv, wrote [${written}]")
  endif()
endforeach()
if(EXISTS "/tmp/absolute_escape.csv" OR EXISTS "${WORK}/escaped.csv" OR EXISTS "${WORK}/../escaped.csv")
  message(FATAL_ERROR "a motion name chose a path outside --out")
endif()

# An unwritable --out fails at once (before a 10 s run) with exit 2 and the path named.
file(WRITE "${WORK}/a_file" "")
execute_process(COMMAND ${EXE} "${MOTION}" --out "${WORK}/a_file/sub" --duration 10
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--out")
  message(FATAL_ERROR "--out under a file: exit ${rc}, expected 2 naming --out:\n${out}${err}")
endif()
if(NOT out STREQUAL "")
  message(FATAL_ERROR "--out under a file: printed a summary although nothing ran:\n${out}")
endif()
file(REMOVE_RECURSE "${WORK}")
