#include "scope/assets.hpp"

// The files are assembled in as they are (.incbin), each followed by its end symbol; CMake names
// the paths and rebuilds this file when one changes (OBJECT_DEPENDS).
#define CREST_INCBIN(name, file)                                                          \
  __asm__(".section .rodata\n.balign 16\n.global " #name "\n.hidden " #name "\n" #name    \
          ":\n.incbin \"" file "\"\n.global " #name "_end\n.hidden " #name "_end\n" #name \
          "_end:\n.previous\n");                                                          \
  extern "C" const char name[];                                                           \
  extern "C" const char name##_end[]

CREST_INCBIN(crest_scope_index_html, CREST_SCOPE_WEB_DIR "/index.html");
CREST_INCBIN(crest_scope_js, CREST_SCOPE_WEB_DIR "/scope.js");
CREST_INCBIN(crest_scope_chartjs, CREST_CHARTJS_FILE);

namespace crest::scope {

const Asset* FindAsset(std::string_view path) {
  static const Asset assets[] = {
      {"/",
       "text/html; charset=utf-8",
       {crest_scope_index_html,
        static_cast<size_t>(crest_scope_index_html_end - crest_scope_index_html)}},
      {"/scope.js",
       "text/javascript; charset=utf-8",
       {crest_scope_js, static_cast<size_t>(crest_scope_js_end - crest_scope_js)}},
      {"/chart.min.js",
       "text/javascript; charset=utf-8",
       {crest_scope_chartjs, static_cast<size_t>(crest_scope_chartjs_end - crest_scope_chartjs)}},
  };
  for (const Asset& a : assets)
    if (a.path == path || (a.path == "/" && path == "/index.html")) return &a;
  return nullptr;
}

}  // namespace crest::scope
