#include "server/web_assets.h"

#include <array>

namespace vigil::server {

const WebAsset* find_web_asset(std::string_view path) {
  static const std::array<WebAsset, 4> assets = {{
      {"/", "text/html; charset=utf-8", web::web_index_html()},
      {"/app.js", "text/javascript; charset=utf-8", web::web_app_js()},
      {"/app.css", "text/css; charset=utf-8", web::web_app_css()},
      {"/favicon.svg", "image/svg+xml", web::web_favicon_svg()},
  }};
  for (const WebAsset& a : assets)
    if (a.path == path) return &a;
  return nullptr;
}

}  // namespace vigil::server
