# Writes OUT, a C++ file whose comap::view::page_html() returns the text of IN.
file(READ "${IN}" content)
string(FIND "${content}" ")comap_page\"" clash)
if(NOT clash EQUAL -1)
  message(FATAL_ERROR "${IN} holds the raw string's delimiter )comap_page\"")
endif()
file(WRITE "${OUT}" "// Generated from ${IN} by embed_page.cmake: edit the page, not this.\n#include \"comap/view/page.hpp\"\n\nnamespace comap::view {\n\nstd::string_view page_html() {\n  return R\"comap_page(${content})comap_page\";\n}\n\n}  // namespace comap::view\n")
