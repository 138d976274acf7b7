// Where the tool keeps files it can always rebuild (the default body, for one): a per-user
// cache folder that every process shares.
#pragma once

#include <string>

namespace glamr {

// $GLAMR_CACHE_DIR, else $XDG_CACHE_HOME/glamr, else $HOME/.cache/glamr; "" when caching is
// turned off (GLAMR_CACHE=0 or off) or no location is known. The folder may not exist yet.
std::string UserCacheDir();

// 64-bit FNV-1a of `text`, as 16 hex digits: a short, stable file-name key (not a secure hash).
std::string Fnv1aHex(const std::string& text);

}  // namespace glamr
