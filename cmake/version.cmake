# Writes OUT, the header with the project's VERSION and, when SRC is a git checkout, its commit
# ("-dirty" with uncommitted changes to tracked files). Rewritten only when it changes, so a build
# recompiles one file when the commit moves.
set(commit "")
execute_process(COMMAND git -C "${SRC}" rev-parse --short=12 HEAD OUTPUT_VARIABLE commit RESULT_VARIABLE rc
                OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(rc EQUAL 0)
  execute_process(COMMAND git -C "${SRC}" status --porcelain --untracked-files=no OUTPUT_VARIABLE dirty
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(dirty)
    set(commit "${commit}-dirty")
  endif()
else()
  set(commit "")
endif()
file(WRITE "${OUT}.tmp" "#pragma once\n#define SOFTCONTACT_VERSION \"${VERSION}\"\n#define SOFTCONTACT_COMMIT \"${commit}\"\n")
execute_process(COMMAND "${CMAKE_COMMAND}" -E copy_if_different "${OUT}.tmp" "${OUT}")
file(REMOVE "${OUT}.tmp")
