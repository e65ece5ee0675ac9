/**
 * @file serve_web.hpp
 * @brief The page of `endo serve`, embedded at build time (tools/embed_web.cmake generates the
 *        table from the files in tools/endo/web).
 */
#pragma once

#include <cstddef>

namespace endo::tool {

/// One file of the page.
struct WebAsset {
  const char* path;           ///< URL path, "/index.html"
  const unsigned char* data;  ///< contents
  size_t size;                ///< bytes
};

/// Every file of tools/endo/web, sorted by name.
extern const WebAsset kWebAssets[];
/// Entries in kWebAssets.
extern const size_t kWebAssetCount;

}  // namespace endo::tool
