# Writes the checksum ccache hashes in place of the tests' precompiled header
# (ccache's pch_external_checksum; tests/CMakeLists.txt): the SHA-256 of the
# header's preprocessed text under the header's own flags. GCC's .gch embeds
# the build folder's path, so hashing it would miss the cache from every other
# clone path; the preprocessed text is the same wherever the clone is, and it
# changes whenever a precompiled header (or a flag that selects its code) does.
# Flags that change the compiled code without changing the text (-O levels)
# are on each test source's own command line, which ccache hashes too.
#
#   cmake -DCOMPILER=... -DRSP=flags.rsp -DHEADER=cmake_pch.hxx -DOUT=cmake_pch.hxx.gch.sum -P pch_checksum.cmake
foreach(var COMPILER RSP HEADER OUT)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "pch_checksum.cmake: -D${var}=... is required")
  endif()
endforeach()
execute_process(
  COMMAND ${COMPILER} @${RSP} -x c++ -E -P -include ${HEADER} /dev/null
  OUTPUT_VARIABLE text
  ERROR_VARIABLE errors
  RESULT_VARIABLE status)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "pch_checksum.cmake: preprocessing ${HEADER} failed (${status}):\n${errors}")
endif()
string(SHA256 sum "${text}")
file(WRITE "${OUT}.tmp" "${sum}\n")
file(RENAME "${OUT}.tmp" "${OUT}")
