# Writes OUTPUT (a header defining GRANULAR_GIT_DESCRIBE) from `git describe`
# of SOURCE_DIR, at build time, so that a run's manifest names the commit the
# binary was built from and not the one the build tree was configured at.
# The file is rewritten only when the text changes: a build without a new
# commit recompiles nothing.
execute_process(
  COMMAND git describe --always --dirty --tags
  WORKING_DIRECTORY ${SOURCE_DIR}
  OUTPUT_VARIABLE describe
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT describe)
  set(describe "unknown")
endif()
set(text "#pragma once\n#define GRANULAR_GIT_DESCRIBE \"${describe}\"\n")
if(EXISTS ${OUTPUT})
  file(READ ${OUTPUT} old)
endif()
if(NOT "${old}" STREQUAL "${text}")
  file(WRITE ${OUTPUT} "${text}")
endif()
