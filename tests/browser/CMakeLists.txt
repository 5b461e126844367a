# Browser test of pitwall-view: headless Debian chromium driven by
# puppeteer-core (pinned in package.json / package-lock.json, installed by
# tools/setup.sh with npm ci). Skipped (exit 77) only when chromium is missing.
find_program(NODE_EXECUTABLE node)
if(NODE_EXECUTABLE)
  set(BROWSER_TEST_COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/view.test.mjs
    --bin ${PROJECT_BINARY_DIR}/bin --out ${PROJECT_BINARY_DIR}/test-out/browser --domain 151)
else()
  set(BROWSER_TEST_COMMAND sh -c "echo 'node is missing: run tools/setup.sh (installs nodejs, npm, chromium)'; exit 1")
endif()
math(EXPR BROWSER_TIMEOUT "420 * ${PITWALL_TIMEOUT_SCALE}")  # tests/CMakeLists.txt
add_test(NAME browser.view COMMAND ${BROWSER_TEST_COMMAND})
set_tests_properties(browser.view PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT ${BROWSER_TIMEOUT} RUN_SERIAL TRUE)
