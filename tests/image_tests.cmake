# Image regression tests, as data: every quick-tier case of a `relief regress` suite becomes one ctest,
# `relief regress SUITE --filter ^NAME$`, so failures show one by one and cases run in parallel. The
# suites (reference_images/suite.json, reference_images/peer/suite.json) hold the scenes, references,
# metrics and the measured thresholds.
function(relief_regress_suite suite)
  file(READ "${PROJECT_SOURCE_DIR}/${suite}" text)
  string(JSON count LENGTH "${text}" cases)
  math(EXPR last "${count} - 1")
  foreach(i RANGE ${last})
    string(JSON name GET "${text}" cases ${i} name)
    string(JSON tiers ERROR_VARIABLE no_tiers GET "${text}" cases ${i} tiers)
    if(NOT no_tiers AND NOT tiers MATCHES "\"quick\"")
      continue()  # peer- or full-only cases run on demand
    endif()
    add_test(NAME image.${name}
             COMMAND $<TARGET_FILE:relief> regress ${PROJECT_SOURCE_DIR}/${suite} --filter ^${name}$ --tier quick
                     --output ${CMAKE_CURRENT_BINARY_DIR}/regress_output)
    set_tests_properties(image.${name} PROPERTIES LABELS image TIMEOUT 300)
  endforeach()
endfunction()
