# tests/io: besides the Catch cases of view.cpp, the viewer in a real browser and the
# freshness of the embedded page.
#  - view_browser.py runs test_io_view's case "view: browser pages" to write the pages, loads
#    them in headless chromium (Debian's package) and checks the pictures; it exits 77
#    (SKIPPED) only when chromium is not installed.
#  - the committed tec/io/detail/view_template.hpp must be what view_template.html makes.
add_test(NAME "io/view: chromium draws the pages"
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/io/view_browser.py
                 $<TARGET_FILE:test_io_view> ${CMAKE_CURRENT_BINARY_DIR}/view_pages)
set_tests_properties("io/view: chromium draws the pages" PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
add_test(NAME "io/view: the embedded page is current"
         COMMAND ${CMAKE_COMMAND} -DCHECK=ON -DIN=${PROJECT_SOURCE_DIR}/include/tec/io/view_template.html
                 -DOUT=${PROJECT_SOURCE_DIR}/include/tec/io/detail/view_template.hpp
                 -P ${PROJECT_SOURCE_DIR}/cmake/embed_view_template.cmake)
