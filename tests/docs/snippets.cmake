# Every ```cpp block of README.md and docs/*.md is compiled by the test suite. A block is
# marked by the HTML comment on the line before it (invisible when the Markdown is shown):
#   <!-- compile: double float [context=NAME] [scope=namespace] [continue] -->
# - `double` compiles the block as written, `float` once more with every word `double`
#   replaced by `float` (the text's "for float, write float for double");
# - a block with `int main` is a whole program; any other block is a fragment, placed in a
#   function body (or at namespace scope with `scope=namespace`) after
#   tests/docs/context/snippet_NAME.hpp, which declares what the text assumes the reader has
#   (`cloud`, `world_T_ee`, ...); its #include lines are moved to the top;
# - `continue` appends the block to the previous one of the same file (the text goes on).
# An unmarked cpp block is a configure error. The check is syntax-only (-fsyntax-only, with
# TEC_COMPILED defined so that tec::compiled's templates are declared, not instantiated): it
# catches wrong names, types and signatures in seconds per block, not a full build's minutes.
set(tec_snippet_dir ${CMAKE_CURRENT_BINARY_DIR}/snippets)
file(REMOVE_RECURSE ${tec_snippet_dir})
set(tec_snippet_flags -std=c++20 -fsyntax-only -Wall -Wextra -Werror -Wno-unused-variable -Wno-unused-but-set-variable
    -DTEC_COMPILED=1 -DTEC_DATA_DIR="${TEC_DATA_DIR}"
    -I${PROJECT_SOURCE_DIR}/include -I${CMAKE_CURRENT_SOURCE_DIR}/docs/context)
foreach(dep Eigen3::Eigen Spectra::Spectra nanoflann::nanoflann urdfdom::urdfdom_model)
  if(TARGET ${dep})
    get_target_property(dirs ${dep} INTERFACE_INCLUDE_DIRECTORIES)
    foreach(d IN LISTS dirs)
      if(d AND NOT d IN_LIST CMAKE_CXX_IMPLICIT_INCLUDE_DIRECTORIES AND NOT d STREQUAL "/usr/include")
        list(APPEND tec_snippet_flags -isystem ${d})
      endif()
    endforeach()
  endif()
endforeach()

function(tec_write_snippet unit code scalar context scope)
  if(scalar STREQUAL "float")
    foreach(pass 1 2)   # twice: "double double" shares the character between matches
      string(REGEX REPLACE "([^A-Za-z0-9_])double([^A-Za-z0-9_])" "\\1float\\2" code "${code}")
    endforeach()
  endif()
  set(includes "#include <tec/tec.hpp>\n")
  if(context)
    string(APPEND includes "#include <snippet_${context}.hpp>\n")
  endif()
  # #include lines go to the top, the rest is the body.
  string(REGEX MATCHALL "#include[^\n]*" block_includes "${code}")
  string(REGEX REPLACE "#include[^\n]*\n" "" body "${code}")
  foreach(inc IN LISTS block_includes)
    string(APPEND includes "${inc}\n")
  endforeach()
  if(body MATCHES "int main\\(" OR scope STREQUAL "namespace")
    set(text "${includes}\n${body}")
  else()
    set(text "${includes}\ntemplate <class Scalar>\nvoid tec_snippet() {\n${body}}\ntemplate void tec_snippet<${scalar}>();\n")
  endif()
  file(WRITE ${unit} "${text}")
endfunction()

# Reads the Markdown as one string (no CMake lists: C++ is full of ';').
file(GLOB tec_doc_files ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/docs/*.md)
foreach(doc IN LISTS tec_doc_files)
  file(RELATIVE_PATH doc_name ${PROJECT_SOURCE_DIR} ${doc})
  file(READ ${doc} rest)
  set(count 0)
  set(previous "")
  while(TRUE)
    string(REGEX MATCH "\n```(cpp|c\\+\\+)[^\n]*\n" opening "${rest}")
    if(NOT opening)
      break()
    endif()
    string(FIND "${rest}" "${opening}" at)
    string(SUBSTRING "${rest}" 0 ${at} before)
    string(LENGTH "${opening}" opening_length)
    math(EXPR code_at "${at} + ${opening_length}")
    string(SUBSTRING "${rest}" ${code_at} -1 rest)
    string(FIND "${rest}" "\n```" close)
    if(close EQUAL -1)
      message(FATAL_ERROR "${doc_name}: a C++ block is not closed")
    endif()
    math(EXPR code_length "${close} + 1")
    string(SUBSTRING "${rest}" 0 ${code_length} code)
    math(EXPR after "${close} + 4")
    string(SUBSTRING "${rest}" ${after} -1 rest)
    math(EXPR count "${count} + 1")
    # The marker is the last line before the block.
    if(NOT before MATCHES "<!-- compile:([^\n]*)-->[ \t]*$")
      message(FATAL_ERROR "${doc_name}: C++ block ${count} has no '<!-- compile: ... -->' line right before it "
                          "(tests/docs/snippets.cmake): every snippet is compiled by the tests")
    endif()
    set(block_marker "${CMAKE_MATCH_1}")
    if(block_marker MATCHES "continue")
      string(PREPEND code "${previous}")
    endif()
    set(previous "${code}")
    set(context "")
    if(block_marker MATCHES "context=([A-Za-z0-9_-]+)")
      set(context ${CMAKE_MATCH_1})
    endif()
    set(scope "function")
    if(block_marker MATCHES "scope=namespace")
      set(scope "namespace")
    endif()
    if(context STREQUAL "urdf" AND NOT TEC_HAVE_URDF)
      continue()   # needs urdfdom's headers
    endif()
    set(compiled OFF)
    foreach(scalar double float)
      if(block_marker MATCHES "(^| )${scalar}( |$)")
        set(compiled ON)
        string(MAKE_C_IDENTIFIER "${doc_name}_${count}_${scalar}" unit)
        tec_write_snippet(${tec_snippet_dir}/${unit}.cpp "${code}" ${scalar} "${context}" ${scope})
        add_test(NAME "docs: ${doc_name} block ${count} (${scalar}) compiles"
                 COMMAND ${CMAKE_CXX_COMPILER} ${tec_snippet_flags} ${tec_snippet_dir}/${unit}.cpp)
      endif()
    endforeach()
    if(NOT compiled)
      message(FATAL_ERROR "${doc_name}: the marker of C++ block ${count} names neither double nor float")
    endif()
  endwhile()
endforeach()
