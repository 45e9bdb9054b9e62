# The web page at `/` (issue 19) in a real browser: headless Chromium (Debian's chromium) driven
# by playwright-core (tools/playwright, npm; it downloads no browser) against the real
# unfold-server on loopback, with and without --token (tests/web/page_test.mjs: uploads of a
# disc, an atlas and two Draco glTFs, canvases, stats, downloads, cancel, the token prompt, no
# console errors or failed requests). Screenshots of each state go to web-screenshots/ in the
# build tree. About 45 s in Release on 2 cores. Not registered in the sanitizer builds (the page does not
# depend on how the server is built, and a sanitized server makes the browser's waits slow).
# Without node, playwright-core or chromium the test is registered and fails, naming
# scripts/install-deps.sh: it is never skipped silently.
if(UNFOLD_SANITIZE OR NOT TARGET unfold-server OR NOT TARGET unfold)
  return()
endif()

find_program(UNFOLD_NODE node)
find_program(UNFOLD_CHROMIUM NAMES chromium chromium-browser)
set(UNFOLD_WEB_SCREENSHOTS ${CMAKE_BINARY_DIR}/web-screenshots)

if(UNFOLD_NODE)
  if(UNFOLD_CHROMIUM)
    set(UNFOLD_WEB_CHROMIUM ${UNFOLD_CHROMIUM})
  else()
    # page_test.mjs reports the missing browser and fails.
    set(UNFOLD_WEB_CHROMIUM chromium-not-found-at-configure-time)
  endif()
  add_test(NAME web_page_test
           COMMAND ${UNFOLD_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/page_test.mjs
                   --server $<TARGET_FILE:unfold-server> --cli $<TARGET_FILE:unfold>
                   --data ${UNFOLD_TEST_DATA} --playwright ${CMAKE_SOURCE_DIR}/tools/playwright
                   --chromium ${UNFOLD_WEB_CHROMIUM} --out ${UNFOLD_WEB_SCREENSHOTS})
else()
  add_test(NAME web_page_test
           COMMAND ${CMAKE_COMMAND} -E echo
                   "web_page_test: node not found at configure time; run scripts/install-deps.sh and reconfigure")
  set_tests_properties(web_page_test PROPERTIES FAIL_REGULAR_EXPRESSION "not found")
endif()
set_tests_properties(web_page_test PROPERTIES TIMEOUT 300)
