# Embeds the viewer page (include/tec/io/view_template.html) in a header as a raw string
# literal, so that tec/io/view.hpp stays header-only. The header is committed; regenerate it
# after editing the page with
#   cmake -DIN=include/tec/io/view_template.html -DOUT=include/tec/io/detail/view_template.hpp \
#         -P cmake/embed_view_template.cmake
# With -DCHECK=ON it writes nothing and fails when OUT is not what IN makes (the test
# "io/view: the embedded page is current" runs it that way).
file(READ "${IN}" page)
if(page MATCHES "\\)tecview\"")
  message(FATAL_ERROR "${IN} contains the raw string's delimiter )tecview\"")
endif()
set(header "#pragma once\n/// \\file\n/// Generated from tec/io/view_template.html by cmake/embed_view_template.cmake: edit the\n/// page, then regenerate (see that script). Not a public header.\n\n#include <string_view>\n\nnamespace tec::detail {\n\ninline constexpr std::string_view view_template = R\"tecview(${page})tecview\";\n\n}  // namespace tec::detail\n")
if(CHECK)
  file(READ "${OUT}" committed)
  if(NOT committed STREQUAL header)
    message(FATAL_ERROR "${OUT} is stale: regenerate it from ${IN} with\n"
                        "  cmake -DIN=${IN} -DOUT=${OUT} -P ${CMAKE_CURRENT_LIST_FILE}")
  endif()
  message(STATUS "${OUT} is current")
else()
  file(WRITE "${OUT}" "${header}")
endif()
