#pragma once
/// @file Tool version and the git revision the library was configured from (provenance).

namespace brachio {
/// Semantic version of brachio, e.g. "0.1.0".
const char* Version() noexcept;
/// Short git revision of the source tree at configure time, or "unknown".
const char* GitRevision() noexcept;
}  // namespace brachio
