#pragma once
// The live view's page (services/view/page/index.html), embedded at build
// time: one HTML file with its script and style, a client of the Foxglove
// WebSocket protocol like any other.

#include <string_view>

namespace comap::view {

std::string_view page_html();

}  // namespace comap::view
